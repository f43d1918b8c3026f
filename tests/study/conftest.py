"""Shared fixtures for the study kit's tests."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "examples" / "studies"
PAPER_STUDY = STUDIES / "paper-pilot.toml"
FIXTURE_DATA = STUDIES / "paper-pilot-fixture"


@pytest.fixture
def paper_text() -> str:
    """The paper's study file as text, to edit into broken variants."""
    return PAPER_STUDY.read_text(encoding="utf-8")


@pytest.fixture
def write_study(tmp_path: Path):
    """Write a study text as tmp/paper-pilot.toml and return its path."""

    def write(text: str, name: str = "paper-pilot.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


def fast_study_text(paper_text: str, *, keep_audio: bool = False, time_limit_s: int = 120) -> str:
    """The paper's study with the small-model profile, the fast voice, a shorter time limit and the sim body
    at 5x speed (its gestures are timed to the speech, and each turn waits for its gesture's end; tests)."""
    text = paper_text.replace('profile = "paper"', 'profile = "botson"').replace('voice = "piper"', 'voice = "espeak"')
    text = text.replace('body = "sim://"', 'body = "sim://?time_scale=0.2"')
    text = text.replace("time_limit_s = 300", f"time_limit_s = {time_limit_s}")
    return text.replace("keep_audio = false", f"keep_audio = {'true' if keep_audio else 'false'}")


SCRIPT = """
[conditions.botson]
lines = ["Hi Botson, can you help me with a crossword?", { say = "What is a five letter word for sea?", pause_s = 0.2 }]
[conditions.voice-only]
lines = ["Is three down LATE?"]
[survey]
helpful_voice = ["7", 5]
helpful_botson = 3
trust_preference = 3
gestures_engagement = "4"
comfort = 4
more_fun = ["robot", "1"]
liked = "The gestures."
"""
"""A scripted participant: two lines for Botson, one for the voice-only agent, a bad answer re-asked per kind."""
