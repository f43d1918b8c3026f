"""The simulated body: plays host-library gestures in real time with the firmware's semantics.

Accepts a gesture (GestureStarted), refuses a second one while the first plays
(BUSY: play returns False), clamps to the joint limits, limits speed, emits
PoseSent at about rate_hz while moving, returns to rest, then GestureDone.
Verbs for tests: played(), angles(), poses().
"""

from __future__ import annotations

import asyncio
import contextlib
import random
from collections import deque

from botson.body.gesture import Gesture, GestureError, Keyframe
from botson.body.joints import REST_ANGLES, as_dict
from botson.body.library import bundled, resolve
from botson.body.motion import Segment, plan
from botson.events import EventBus, GestureDone, GestureStarted, PoseSent, StageError

KEEP_POSES = 5000
"""Poses the simulated body remembers (the newest): `botson sim` runs for hours at 50 poses a second."""


def next_seed(base: int | None, plays: int) -> int:
    """The seed of a play: base + play count when the body has a seed, else random (16 bits)."""
    if base is None:
        return random.randrange(65536)
    return (base + plays) % 65536


class SimBody:
    """A body that exists only in software, indistinguishable from the serial body to the turn loop."""

    def __init__(
        self,
        bus: EventBus,
        seed: int | None = None,
        library: dict[str, Gesture] | None = None,
        rate_hz: float = 25.0,
        time_scale: float = 1.0,
        name: str = "sim",
    ) -> None:
        self.name = name
        self.bus = bus
        self.seed = seed
        self.library = library if library is not None else bundled()
        self.rate_hz = rate_hz
        self.time_scale = time_scale
        """Wall seconds per body second (tests use < 1 to play faster)."""
        self._pose: tuple[float, ...] = tuple(float(a) for a in REST_ANGLES)
        self._played: list[str] = []
        self._poses: deque[dict[str, float]] = deque(maxlen=KEEP_POSES)
        self._task: asyncio.Task[None] | None = None
        self._idle = asyncio.Event()
        self._idle.set()
        self._turn = 0

    @property
    def available(self) -> bool:
        """Always: a simulated body can't be unplugged."""
        return True

    @property
    def busy(self) -> bool:
        """True while a gesture or a move to rest is playing."""
        return not self._idle.is_set()

    def played(self) -> list[str]:
        """Names of the gestures accepted so far, in order."""
        return list(self._played)

    def angles(self) -> dict[str, float]:
        """The current pose, {joint: degrees}."""
        return as_dict(self._pose)

    def poses(self) -> list[dict[str, float]]:
        """Every pose emitted as PoseSent so far."""
        return list(self._poses)

    async def start(self) -> None:
        """Nothing to connect: emit the rest pose so a viewer can draw the robot."""
        self._emit_pose()

    async def play(self, gesture: str, seed: int | None = None, turn: int = 0) -> bool:
        """Start a gesture from the library; False (BUSY) if one is playing, or if it's unknown."""
        if self.busy:
            return False
        try:
            found = resolve(gesture, self.library)
        except GestureError as exc:
            self.bus.emit(StageError(stage="body", message=str(exc), turn=turn))
            return False
        chosen = seed if seed is not None else next_seed(self.seed, len(self._played))
        return self.play_frames(found.name, found.keyframes(chosen), turn)

    def play_frames(self, name: str, frames: list[Keyframe], turn: int = 0) -> bool:
        """Start playing keyframes as a gesture called name (also for gestures authored elsewhere)."""
        if self.busy:
            return False
        self._turn = turn
        self._played.append(name)
        self._idle.clear()
        self.bus.emit(GestureStarted(gesture=name, body=self.name, turn=turn))
        self._task = asyncio.get_running_loop().create_task(self._run(name, frames))
        return True

    async def play_keyframes(self, name: str, frames: list[Keyframe], turn: int = 0) -> bool:
        """Start checked keyframes (a composed gesture) as a gesture called name; False if busy."""
        return self.play_frames(name, frames, turn)

    async def _run(self, name: str, frames: list[Keyframe]) -> None:
        """Play the frames, then make sure we end at rest, then GestureDone."""
        try:
            await self._follow(plan(self._pose, frames))
            await self._follow(plan(self._pose, [Keyframe(0, REST_ANGLES)]))
            self.bus.emit(GestureDone(gesture=name, turn=self._turn))
        finally:
            self._idle.set()

    async def _follow(self, segments: list[Segment]) -> None:
        """Move through segments on one timeline (late ticks don't add up), a pose every tick."""
        tick_s = 1.0 / self.rate_hz
        loop = asyncio.get_running_loop()
        started = loop.time()
        segment_start_s = 0.0
        for segment in segments:
            while True:
                elapsed_s = (loop.time() - started) / self.time_scale - segment_start_s
                self._pose = segment.at(elapsed_s)
                self._emit_pose()
                left_s = segment.duration_s - elapsed_s
                if left_s <= 0:
                    break
                await asyncio.sleep(min(tick_s, left_s) * self.time_scale)
            segment_start_s += segment.duration_s

    def _emit_pose(self) -> None:
        """Record the current pose and tell the bus."""
        pose = as_dict(self._pose)
        self._poses.append(pose)
        self.bus.emit(PoseSent(angles_deg=pose, turn=self._turn))

    async def look(self, neck_deg: float, ms: int = 100) -> bool:
        """Turn the neck alone (head tracking, like the firmware's NECK); False while a gesture plays."""
        if self.busy:
            return False
        low, high = 45.0, 135.0
        pose = list(self._pose)
        pose[-1] = min(high, max(low, float(neck_deg)))
        self._pose = tuple(pose)
        self._emit_pose()
        return True

    async def wait_idle(self, timeout_s: float) -> bool:
        """Wait until the gesture is done and the body is at rest; False on timeout."""
        try:
            await asyncio.wait_for(self._idle.wait(), timeout_s)
        except TimeoutError:
            return False
        return True

    async def rest(self) -> None:
        """Stop any gesture and go to rest (always accepted, like the firmware's REST)."""
        stopped = await self._cancel()
        self._idle.clear()
        try:
            await self._follow(plan(self._pose, [Keyframe(0, REST_ANGLES)]))
        finally:
            self._idle.set()
        if stopped:
            self.bus.emit(GestureDone(gesture=stopped, turn=self._turn))

    async def _cancel(self) -> str:
        """Cancel the running gesture, if any; the name of the one stopped, or ''."""
        task, self._task = self._task, None
        if not task or task.done():
            return ""
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task
        return self._played[-1]

    async def close(self) -> None:
        """Stop moving."""
        await self._cancel()
