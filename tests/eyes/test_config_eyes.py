"""[eyes], the presence trigger and brain.vision in botson.toml: off by default, bad values name themselves."""

from __future__ import annotations

import json

import pytest

from botson.cli.main import main
from botson.config import load_config
from botson.errors import ConfigError
from botson.trigger.presence import PresenceTrigger, attach_presence
from botson.trigger.triggers import make_trigger


def test_the_camera_is_off_by_default_and_so_are_tracking_and_vision() -> None:
    config = load_config(None, {})
    assert config.eyes.camera == "" and not config.eyes.track and not config.brain.vision


@pytest.mark.parametrize(("key", "value", "words"), [
    ("eyes.detector", "yolo", "eyes.detector = 'yolo': allowed values are mediapipe, mediapipe-short, haar"),
    ("eyes.mount", "hat", "eyes.mount = 'hat': allowed values are head, body"),
    ("eyes.min_score", 2.0, "eyes.min_score = 2.0: allowed values are 0 to 1"),
    ("eyes.fps", 0.0, "eyes.fps = 0.0: allowed values are 0.1 to 60"),
    ("trigger.kind", "face", "allowed values are keyboard, gpio, web, always, hands-free, presence"),
    ("eyes.track", "yes", "eyes.track = 'yes': expected bool"),
])
def test_bad_eyes_values_are_refused_naming_the_key(key: str, value: object, words: str) -> None:
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        load_config(None, {key: value})


def test_presence_trigger_from_config_and_it_needs_a_camera() -> None:
    trigger = make_trigger(load_config(None, {"trigger.kind": "presence", "trigger.presence_ms": 500}).trigger)
    assert isinstance(trigger, PresenceTrigger) and trigger.presence_s == 0.5

    class Eyeless:
        eyes = None

    with pytest.raises(ConfigError, match="needs a camera: set eyes.camera"):
        attach_presence(trigger, Eyeless())


def test_doctor_shows_the_pinned_eyes_engines(capsys: pytest.CaptureFixture[str]) -> None:
    main(["doctor", "--json"])
    rows = {row["what"]: row for row in json.loads(capsys.readouterr().out)["findings"]}
    assert rows["eyes mediapipe"]["status"] == "ok" and "face_detection_full_range" in rows["eyes mediapipe"]["detail"]
    assert rows["eyes opencv"]["detail"].startswith("opencv-python-headless 4.")
    assert "eyes camera" in rows
