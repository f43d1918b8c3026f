"""What the face shows at an instant, and how it follows the conversation's events.

The animator listens to the bus: the sentiment sets the expression, the
voice's AudioStarted/AudioEnded open and close the mouth (following the
loudness of the audio being played, which AudioStarted carries; a
syllable-rate movement when an event has none, e.g. a realtime model's voice),
the eyes look where the eyes organ sees the nearest person (FacesSeen; ahead
when nobody is there), and blink on a seeded random schedule, so a seed
gives the same face.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from botson.events import (
    LOUDNESS_FRAME_MS,
    AudioEnded,
    AudioStarted,
    Event,
    FacesSeen,
    SentimentKnown,
)

EXPRESSIONS = ("neutral", "greeting", "happy", "sad", "serious", "dance")
BLINK_MS = 150
"""How long a blink keeps the eyes shut, ms."""
BLINK_GAP_S = (2.0, 6.0)
"""Seconds between blinks, drawn per blink."""
SYLLABLE_HZ = 4.0
"""How fast the mouth moves while speaking without a loudness envelope."""


@dataclass(frozen=True)
class FaceState:
    """One frame of the face."""

    expression: str = "neutral"
    eyes_open: float = 1.0
    """0 shut .. 1 open."""
    mouth_open: float = 0.0
    """0 closed .. 1 wide open."""
    gaze_x: float = 0.0
    """Where the eyes look: -1 the robot's left .. 1 its right (drawn mirrored: its right is the viewer's left)."""


class FaceAnimator:
    """Turns events and time into FaceStates; a seeded blink schedule."""

    def __init__(self, seed: int = 0) -> None:
        self._random = random.Random(seed)
        self.expression = "neutral"
        self.gaze_x = 0.0
        self._speaking_since_s: float | None = None
        self._loudness: list[float] = []
        self._loudness_frame_s = 0.02
        self._next_blink_s = self._random.uniform(*BLINK_GAP_S)

    def on_event(self, event: Event, now_s: float) -> None:
        """Follow one bus event."""
        if isinstance(event, SentimentKnown) and event.sentiment in EXPRESSIONS:
            self.expression = event.sentiment
        elif isinstance(event, AudioStarted):
            self.speak(event.loudness, LOUDNESS_FRAME_MS / 1000, now_s)
        elif isinstance(event, FacesSeen):
            self.look(2 * event.x - 1 if event.count else 0.0)  # the display faces the way the camera does
        elif isinstance(event, AudioEnded):
            self._speaking_since_s, self._loudness = None, []

    def speak(self, loudness: list[float], frame_s: float, now_s: float) -> None:
        """The audio now starting, as a loudness envelope (0..1 per frame_s; empty: syllables): the mouth follows it."""
        self._speaking_since_s, self._loudness, self._loudness_frame_s = now_s, list(loudness), frame_s

    def look(self, gaze_x: float) -> None:
        """Look towards the person (from the eyes organ): -1 left .. 1 right."""
        self.gaze_x = max(-1.0, min(1.0, gaze_x))

    def state_at(self, now_s: float) -> FaceState:
        """The face at now_s (seconds, the same clock as on_event's)."""
        return FaceState(self.expression, self._eyes(now_s), self._mouth(now_s), self.gaze_x)

    def _eyes(self, now_s: float) -> float:
        """Open, except during a blink."""
        while now_s > self._next_blink_s + BLINK_MS / 1000:
            self._next_blink_s += self._random.uniform(*BLINK_GAP_S)
        return 0.0 if now_s >= self._next_blink_s else 1.0

    def _mouth(self, now_s: float) -> float:
        """Closed when silent; the loudness (or syllables) while speaking."""
        if self._speaking_since_s is None:
            return 0.0
        elapsed_s = now_s - self._speaking_since_s
        if self._loudness:
            index = int(elapsed_s / self._loudness_frame_s)
            return self._loudness[index] if 0 <= index < len(self._loudness) else 0.0
        return 0.5 + 0.5 * math.sin(2 * math.pi * SYLLABLE_HZ * elapsed_s) ** 2 * 0.8

