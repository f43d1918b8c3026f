"""The eyes at run time: take frames, find faces, turn the neck, keep the latest frame for the model.

Off unless eyes.camera is set. A missing camera is one StageError and the robot goes
on without eyes; a camera lost mid-run stops tracking (the conversation goes on)
and is retried every retry_s until it is back. Frames live only in memory:
`snapshot_jpeg()` hands the latest one to the brain; nothing is written anywhere.
Tracking pauses on GestureStarted (a gesture owns the neck) and resumes on GestureDone.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from botson.config import EyesConfig
from botson.errors import BotsonError
from botson.events import (
    CameraChanged,
    Event,
    EventBus,
    FacesSeen,
    GestureDone,
    GestureStarted,
    SpeechEnded,
    StageError,
)
from botson.eyes.detectors import FaceDetector, make_detector
from botson.eyes.faces import Face, describe
from botson.eyes.sources import CameraLost, Frame, FrameSource, make_source
from botson.eyes.track import NeckTracker, TrackSettings
from botson.eyes.vision import jpeg_of

MAX_SIDE_PX = 512
"""The frame the model gets is at most this wide or high (a few tens of kB as JPEG)."""
GAZE_STEP = 0.08
"""FacesSeen again when the followed person moved this far (fraction of the frame's width): the face looks there."""

FacesListener = Callable[[float, list[Face]], None]
"""Called with (frame time s, faces) for every frame (the presence trigger listens)."""


@runtime_checkable
class Looks(Protocol):
    """A body with a neck the eyes can turn (sim://, serial bodies on protocol 2)."""

    async def look(self, neck_deg: float, ms: int = 100) -> bool:
        """Turn the neck alone; False when refused."""
        ...


class Eyes:
    """Camera → faces → neck, and the last frame kept for the brain."""

    def __init__(self, config: EyesConfig, bus: EventBus, body: Any = None,
                 open_source: Callable[[], FrameSource] | None = None,
                 detector: FaceDetector | None = None, retry_s: float = 2.0) -> None:
        self.config = config
        self.bus = bus
        self.body = body if isinstance(body, Looks) else None
        self._open_source = open_source or (lambda: make_source(config.camera, config.width, config.fps))
        self._detector = detector
        self.retry_s = retry_s
        self.tracker = NeckTracker(TrackSettings(fov_deg=config.fov_deg, mount=config.mount))
        self.faces: list[Face] = []
        self.frame: Frame | None = None
        self.listeners: list[FacesListener] = []
        self._source: FrameSource | None = None
        self._task: asyncio.Task[None] | None = None
        self._reported = False
        self._seen_x = 0.5
        """The followed face's x in the last FacesSeen."""
        self.turn_frame: Frame | None = None
        """The frame at the end of the person's last turn (SpeechEnded): what the model gets."""
        self.turn_faces: list[Face] = []
        self.frames_dir: Path | None = None
        """Only a study file with keep_frames sets this: then each turn's frame is saved there as JPEG."""
        self._turns_saved = 0
        bus.listen(self._on_event)

    @property
    def camera_on(self) -> bool:
        """True while frames are being taken."""
        return self._source is not None

    async def start(self) -> None:
        """Load the detector and start taking frames in the background (never raises for a missing camera)."""
        if self._detector is None:
            self._detector = await asyncio.to_thread(make_detector, self.config.detector, self.config.min_score)
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def _run(self) -> None:
        """Open the camera (again and again while it is missing), then take frames until it ends."""
        while True:
            if await self._open() and await self._take_frames():
                return  # a file source ended
            await asyncio.sleep(self.retry_s)

    async def _open(self) -> bool:
        """Open the source; one StageError per outage."""
        try:
            self._source = await asyncio.to_thread(self._open_source)
        except BotsonError as exc:
            self._lost(str(exc))
            return False
        self._reported = False
        self.bus.emit(CameraChanged(on=True, source=self._source.name))
        return True

    def _lost(self, message: str) -> None:
        """The camera is missing or went away: say so once, stop tracking, go on."""
        if self._source is not None:
            with contextlib.suppress(Exception):
                self._source.close()
            self._source = None
            self.bus.emit(CameraChanged(on=False, message=message))
        self._see([], None)
        if not self._reported:
            self._reported = True
            self.bus.emit(StageError(stage="eyes", message=f"{message}; going on without eyes"))

    async def _take_frames(self) -> bool:
        """Frames at eyes.fps until the camera is lost (False) or a file ends (True)."""
        period_s = 1.0 / self.config.fps
        loop = asyncio.get_running_loop()
        due_s = loop.time()
        while self._source is not None:
            try:
                frame = await asyncio.to_thread(self._source.read)
            except CameraLost as exc:
                self._lost(str(exc))
                return False
            if frame is None:
                self._source.close()
                self._source = None
                self.bus.emit(CameraChanged(on=False, message="the video ended"))
                return True
            await self.see(frame)
            due_s = max(due_s + period_s, loop.time() - period_s)  # one timeline: late frames don't add up
            await asyncio.sleep(max(0.0, due_s - loop.time()))
        return False

    async def see(self, frame: Frame) -> list[Face]:
        """One frame: detect, tell the listeners, turn the neck."""
        assert self._detector is not None
        faces = await asyncio.to_thread(self._detector.detect, frame.rgb)
        tracking = self.config.track and self.body is not None
        angle = self.tracker.step(frame.t_s, faces) if tracking else None  # which also follows the person
        if not tracking:
            self.tracker.follow(frame.t_s, faces)
        self._see(faces, frame)
        for listener in list(self.listeners):
            listener(frame.t_s, faces)
        if angle is not None:
            await self._aim(angle)
        return faces

    def _see(self, faces: list[Face], frame: Frame | None) -> None:
        """Keep the latest faces and frame; FacesSeen when the count changes or the followed person moved (the
        face's gaze follows them)."""
        face = self.tracker.lock.person if faces else None  # the person followed, not just the largest face
        x = face.x if face else 0.5
        if len(faces) != len(self.faces) or abs(x - self._seen_x) >= GAZE_STEP:
            self.bus.emit(FacesSeen(count=len(faces), x=round(x, 3)))
            self._seen_x = x
        self.faces, self.frame = faces, frame

    async def _aim(self, angle: float) -> None:
        """Send the neck where the tracker says (eyes.track only)."""
        assert self.body is not None
        if not await self.body.look(angle, round(1000 / self.config.fps)):
            self.tracker.neck_deg = angle  # refused (busy): the next accepted step starts from here

    def _on_event(self, event: Event) -> None:
        """Gestures own the neck: pause tracking while one plays; keep the frame at the end of a turn."""
        if isinstance(event, SpeechEnded):
            self.turn_frame, self.turn_faces = self.frame, list(self.faces)
            self._keep_turn_frame(event.turn)
        elif isinstance(event, GestureStarted):
            self.tracker.pause()
        elif isinstance(event, GestureDone):
            self.tracker.resume()

    def _keep_turn_frame(self, turn: int) -> None:
        """Save the turn's frame, when (and only when) a study said to."""
        if self.frames_dir is None or self.turn_frame is None:
            return
        self.frames_dir.mkdir(parents=True, exist_ok=True)
        self._turns_saved += 1
        name = f"{self._turns_saved:03d}-turn{turn:02d}.jpg"
        (self.frames_dir / name).write_bytes(jpeg_of(self.turn_frame.rgb, MAX_SIDE_PX))

    def sight(self) -> tuple[bytes | None, str]:
        """For the brain: the frame at the end of the turn as a small JPEG (memory only), and one line about it."""
        frame = self.turn_frame or self.frame
        faces = self.turn_faces if self.turn_frame is not None else self.faces
        if frame is None:
            return None, ""
        return jpeg_of(frame.rgb, MAX_SIDE_PX), describe(faces)

    async def finished(self) -> None:
        """Wait until a file source has played to its end (a camera never ends: use a timeout)."""
        if self._task is not None:
            await asyncio.shield(self._task)

    async def close(self) -> None:
        """Stop taking frames and release the camera."""
        if self._task:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        if self._source is not None:
            self._source.close()
            self._source = None
            self.bus.emit(CameraChanged(on=False, message="closed"))
        if self._detector is not None:
            self._detector.close()
