"""The eyes at run time: the neck follows on the sim body, gestures pause it, an unplugged camera comes back."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from pathlib import Path

from botson.body.sim import SimBody
from botson.config import EyesConfig
from botson.events import CameraChanged, Event, EventBus, FacesSeen, GestureStarted, StageError
from botson.eyes.detectors import FaceDetector
from botson.eyes.eyes import Eyes

from .fake_camera import FakeCamera

FAST = EyesConfig(camera="camera:9", track=True, mount="body", fps=30.0)


class KeepOpen:
    """A detector wrapper whose close() leaves the shared session detector alone."""

    def __init__(self, detector: FaceDetector) -> None:
        self.detector, self.name = detector, detector.name

    def detect(self, rgb):  # type: ignore[no-untyped-def]
        return self.detector.detect(rgb)

    def close(self) -> None:
        """The session fixture closes it."""


async def _until(condition: Callable[[], bool], timeout_s: float = 30.0) -> None:
    """Wait (generously) until condition() holds."""
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while not condition():
        assert loop.time() < deadline, "timed out"
        await asyncio.sleep(0.02)


def _eyes(camera: FakeCamera, detector: FaceDetector, body: object = None,
          config: EyesConfig = FAST) -> tuple[Eyes, list[Event], EventBus]:
    bus = EventBus()
    events: list[Event] = []
    bus.listen(events.append)
    body = body if body is not None else SimBody(bus)
    return Eyes(config, bus, body, open_source=camera.open, detector=KeepOpen(detector), retry_s=0.05), events, bus


async def test_the_sim_neck_follows_the_face_and_a_gesture_pauses_it(face_video: Path, detector: FaceDetector) -> None:
    bus = EventBus()
    body = SimBody(bus, time_scale=0.05)
    eyes = Eyes(FAST, bus, body, open_source=FakeCamera(face_video).open, detector=KeepOpen(detector))
    await eyes.start()
    await _until(lambda: body.angles()["neck"] < 85)  # the face starts on the left
    assert eyes.camera_on and eyes.faces
    assert await body.play("happy", seed=1)
    assert eyes.tracker.paused
    await body.wait_idle(30)
    assert not eyes.tracker.paused
    await eyes.close()
    assert not eyes.camera_on


async def test_an_unplugged_camera_stops_tracking_and_comes_back(face_video: Path, detector: FaceDetector) -> None:
    camera = FakeCamera(face_video)
    eyes, events, _ = _eyes(camera, detector)
    await eyes.start()
    await _until(lambda: camera.frames > 3)
    camera.unplug()
    await _until(lambda: not eyes.camera_on)
    await asyncio.sleep(0.3)  # several failed reopenings
    errors = [e for e in events if isinstance(e, StageError)]
    assert len(errors) == 1 and "going on without eyes" in errors[0].message
    assert eyes.faces == []
    camera.plug()
    await _until(lambda: eyes.camera_on and camera.frames > 6)
    assert [e.on for e in events if isinstance(e, CameraChanged)] == [True, False, True]
    assert [e for e in events if isinstance(e, StageError)] == errors, "one error per outage"
    await eyes.close()


async def test_no_camera_is_one_error_and_nothing_else_breaks(face_video: Path, detector: FaceDetector) -> None:
    eyes, events, _ = _eyes(FakeCamera(face_video, plugged=False), detector)
    await eyes.start()
    await _until(lambda: any(isinstance(e, StageError) for e in events))
    assert not eyes.camera_on and eyes.sight() == (None, "")
    await eyes.close()


async def test_faces_seen_is_emitted_on_change_and_the_sight_is_a_small_jpeg(face_video: Path, detector: FaceDetector) -> None:
    camera = FakeCamera(face_video)
    eyes, events, bus = _eyes(camera, detector)
    await eyes.start()
    await _until(lambda: camera.frames > 10)
    await eyes.close()
    seen = [e for e in events if isinstance(e, FacesSeen)]
    assert seen and seen[0].count == 1 and seen[0].x < 0.4
    assert len(seen) < camera.frames / 2, "emitted on change, not every frame"
    jpeg, line = eyes.sight()
    assert jpeg is not None and jpeg[:2] == b"\xff\xd8" and len(jpeg) < 60_000
    assert line == "one person in front of you to your left"
    bus.emit(GestureStarted(gesture="wave"))
    assert eyes.tracker.paused
