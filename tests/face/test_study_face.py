"""The face as a study condition: each condition sets face.kind; a wrong value names its key and the allowed ones."""

from __future__ import annotations

from pathlib import Path

import pytest

from botson.config import load_config
from botson.study.load import load_study
from botson.study.model import StudyError

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "studies" / "face.toml"


def test_the_face_study_switches_face_kind_per_condition() -> None:
    study = load_study(EXAMPLE)
    assert load_config(None, study.condition("face").config_overrides()).face.kind == "web"
    assert load_config(None, study.condition("no-face").config_overrides()).face.kind == "none"


def test_a_condition_without_face_keeps_botson_toml_s() -> None:
    study = load_study(Path(__file__).resolve().parents[2] / "examples" / "studies" / "head-tracking.toml")
    assert "face.kind" not in study.condition("tracking").config_overrides()


def test_a_bad_face_value_names_its_key_and_the_allowed_ones(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(EXAMPLE.read_text().replace('face = "web"', 'face = "hologram"', 1))
    with pytest.raises(StudyError, match="face 'hologram' is not allowed; allowed: none, web, oled, screen"):
        load_study(bad)
