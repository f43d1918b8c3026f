"""The face looks where the eyes see the person: FacesSeen follows the nearest face as it moves, the face's gaze follows it."""

from __future__ import annotations

from pathlib import Path

from luma.core.device import dummy

from botson.config import EyesConfig
from botson.events import EventBus, FacesSeen
from botson.eyes.detectors import FaceDetector
from botson.eyes.eyes import GAZE_STEP, Eyes
from botson.eyes.sources import VideoSource
from botson.face.display import DisplayFace

from .test_eyes import KeepOpen


async def test_the_face_s_gaze_follows_the_person_across_the_frame(face_video: Path, detector: FaceDetector) -> None:
    bus = EventBus()
    events: list[object] = []
    bus.listen(events.append)
    face = DisplayFace(bus, dummy(width=128, height=64, mode="1"))
    eyes = Eyes(EyesConfig(camera="video:x"), bus, detector=KeepOpen(detector))
    source = VideoSource(str(face_video))
    gazes, frames = [], 0
    while (frame := source.read()) is not None:
        await eyes.see(frame)
        gazes.append(face.animator.gaze_x)
        frames += 1
    seen = [e for e in events if isinstance(e, FacesSeen)]
    assert min(gazes) < -0.3 and max(gazes) > 0.4  # the face goes from x = 0.25 (the robot's left) to 0.8
    assert len(seen) < frames / 4, "emitted when the person moved, not every frame"
    assert all(abs(b.x - a.x) >= GAZE_STEP or a.count != b.count for a, b in zip(seen, seen[1:], strict=False))
    eyes._see([], None)  # nobody: the eyes look ahead again
    assert face.animator.gaze_x == 0.0
