"""trigger.kind = "presence": a face in front for about a second starts a conversation, listened to hands-free.

The conversation needs no button: the robot waves, then listens (silently
while the person says nothing) for as long as they are in front of it, and
ends it once they have been gone for absent_ms.

Fed by the eyes (Eyes.listeners) with every frame's faces, on the frames' own
clock, so a video file plays as fast as it decodes and gives the same answer.
A start needs faces in at least min_fraction of the frames of the last
presence_ms (a missed detection doesn't reset it); after a start, nobody seen
for absent_ms marks the person gone (`gone` is set, and `departures` counts it)
and the next arrival can start a new conversation.
"""

from __future__ import annotations

import asyncio
from collections import deque
from collections.abc import Callable
from typing import Any

from botson.errors import ConfigError
from botson.eyes.faces import Face
from botson.trigger.triggers import PressTrigger

LISTEN_MS = 3000
"""A presence conversation listens hands-free in windows this long, checking between them that the person is
still there, milliseconds."""


class PresenceTrigger(PressTrigger):
    """Presses itself when a person has been in front for presence_ms; the conversation is hands-free."""

    name = "presence"
    listen_ms = LISTEN_MS
    """Robot.converse listens hands-free in windows this long while the person is there."""

    def __init__(self, presence_ms: int = 1000, absent_ms: int = 8000, min_fraction: float = 0.7) -> None:
        super().__init__()
        self.presence_s = presence_ms / 1000
        self.absent_s = absent_ms / 1000
        self.min_fraction = min_fraction
        self.present = False
        """True from a start until the person has been gone absent_ms."""
        self.starts = 0
        self.departures = 0
        self.on_arrival: Callable[[], None] | None = None
        """Called at each start (the robot waves: the greeting gesture)."""
        self.gone = asyncio.Event()
        self._window: deque[tuple[float, bool]] = deque()
        self._last_seen_s: float | None = None

    def on_faces(self, t_s: float, faces: list[Face]) -> None:
        """One frame's faces at time t_s (seconds, any monotonic clock)."""
        seen = bool(faces)
        if seen:
            self._last_seen_s = t_s
        self._window.append((t_s, seen))
        while self._window and self._window[0][0] < t_s - self.presence_s:
            self._window.popleft()
        if self.present:
            self._check_gone(t_s)
        elif seen and self._long_enough(t_s):
            self._arrive()

    def _long_enough(self, t_s: float) -> bool:
        """Faces in most frames over a full presence_ms."""
        first_s = self._window[0][0]
        if t_s - first_s < self.presence_s * 0.95 or len(self._window) < 2:
            return False
        return sum(seen for _, seen in self._window) >= self.min_fraction * len(self._window)

    def _arrive(self) -> None:
        """Someone is here: start a conversation."""
        self.present = True
        self.starts += 1
        self.gone.clear()
        if self.on_arrival:
            self.on_arrival()
        self.press()

    def _check_gone(self, t_s: float) -> None:
        """Nobody for absent_ms: the person left."""
        if self._last_seen_s is None or t_s - self._last_seen_s >= self.absent_s:
            self.present = False
            self.departures += 1
            self._window.clear()
            self.gone.set()


def attach_presence(trigger: PresenceTrigger, robot: Any) -> None:
    """Feed the trigger from the robot's eyes and wave (the greeting gesture) when someone arrives."""
    if robot.eyes is None:
        raise ConfigError('trigger.kind = "presence" needs a camera: set eyes.camera '
                          "(camera:0, picamera:, video:FILE or folder:DIR)")
    robot.eyes.listeners.append(trigger.on_faces)
    waves: set[asyncio.Task[Any]] = set()

    def wave() -> None:
        task = asyncio.get_running_loop().create_task(robot.play_gesture("greeting", 0))
        waves.add(task)
        task.add_done_callback(waves.discard)

    trigger.on_arrival = wave
