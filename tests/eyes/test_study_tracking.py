"""Head tracking as a study condition, and frames kept only when a study file says so."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from botson.config import EyesConfig, load_config
from botson.events import EventBus, SpeechEnded
from botson.eyes.detectors import FaceDetector
from botson.eyes.eyes import Eyes
from botson.study.load import load_study
from botson.study.model import StudyError

from .fake_camera import FakeCamera
from .test_eyes import KeepOpen

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "studies" / "head-tracking.toml"


def test_the_head_tracking_study_switches_eyes_track_per_condition() -> None:
    study = load_study(EXAMPLE)
    tracking, still = study.condition("tracking"), study.condition("still")
    assert load_config(None, tracking.config_overrides()).eyes.track is True
    assert load_config(None, still.config_overrides()).eyes.track is False
    assert study.keep_frames is False


def test_a_bad_head_tracking_value_names_its_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(EXAMPLE.read_text().replace("head_tracking = true", 'head_tracking = "yes"', 1))
    with pytest.raises(StudyError, match="head_tracking"):
        load_study(bad)


async def _one_turn(eyes: Eyes, bus: EventBus, camera: FakeCamera) -> None:
    await eyes.start()
    for _ in range(1500):
        if camera.frames > 2 and eyes.frame is not None:
            break
        await asyncio.sleep(0.02)
    bus.emit(SpeechEnded(turn=1))
    await eyes.close()


async def test_frames_are_written_only_when_the_study_keeps_them(face_video: Path, detector: FaceDetector,
                                                                  tmp_path: Path) -> None:
    for keep in (False, True):
        bus, camera = EventBus(), FakeCamera(face_video)
        eyes = Eyes(EyesConfig(camera="camera:9", fps=30.0), bus, open_source=camera.open, detector=KeepOpen(detector))
        folder = tmp_path / f"frames-{keep}"
        if keep:
            eyes.frames_dir = folder
        await _one_turn(eyes, bus, camera)
        saved = sorted(folder.glob("*.jpg")) if folder.exists() else []
        assert [p.name for p in saved] == (["001-turn01.jpg"] if keep else [])
