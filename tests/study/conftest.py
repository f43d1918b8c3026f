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
