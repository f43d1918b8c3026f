"""A study condition sets the turn-taking: the paper's button and half duplex, or hands-free with barge-in."""

from __future__ import annotations

from pathlib import Path

import pytest

from botson.config import load_config
from botson.study.load import load_study
from botson.study.model import StudyError

FOLLOWUP = Path(__file__).resolve().parents[2] / "examples" / "studies" / "hands-free-followup.toml"


def test_the_follow_up_study_compares_button_and_hands_free() -> None:
    study = load_study(FOLLOWUP)
    button, hands_free = study.condition("button"), study.condition("hands-free")
    assert not button.hands_free and hands_free.hands_free
    config = load_config(None, hands_free.config_overrides())
    assert config.trigger.kind == "hands-free" and config.ears.duplex == "full"
    config = load_config(None, button.config_overrides())
    assert config.trigger.kind == "keyboard" and config.ears.duplex == "half"


@pytest.mark.parametrize(("key", "value", "allowed"), [("trigger", "clap", "button, hands-free"),
                                                        ("duplex", "quarter", "half, full, auto")])
def test_a_wrong_turn_taking_value_names_itself(tmp_path: Path, key: str, value: str, allowed: str) -> None:
    text = FOLLOWUP.read_text().replace(f'{key} = "full"' if key == "duplex" else 'trigger = "hands-free"',
                                        f'{key} = "{value}"')
    path = tmp_path / "study.toml"
    path.write_text(text)
    with pytest.raises(StudyError) as caught:
        load_study(path)
    assert f"{key} '{value}' is not allowed; allowed: {allowed}" in str(caught.value)
    assert "\n" not in str(caught.value)
