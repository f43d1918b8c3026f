"""Barge-in: hear the person start talking over the robot, and tell speech from a cough or a door.

While the robot speaks, the mic (echo-free: behind an echo canceller) keeps going
through the voice detector. PAUSE_AFTER_MS of voiced audio fades the voice out at
once, so the person is not talked over while the robot makes up its mind;
CONFIRM_MS of voiced audio (gaps shorter than NOISE_GAP_MS allowed) makes it a
barge-in; a silence of NOISE_GAP_MS before that makes it a noise, and the voice
goes on where it paused.
"""

from __future__ import annotations

from collections import deque
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field

import numpy as np

from botson.ears.base import FRAME_MS, AudioSource
from botson.ears.vad import VoiceDetector
from botson.events import now_ms

PAUSE_AFTER_MS = 100
"""Voiced audio over the robot's voice that fades the voice out, milliseconds."""
CONFIRM_MS = 250
"""Voiced audio that makes an overlap a barge-in; anything shorter is a noise, milliseconds."""
NOISE_GAP_MS = 200
"""Silence that ends an overlap before it was confirmed (a cough, a door), milliseconds."""


@dataclass
class Overlap:
    """A confirmed barge-in: the audio heard from just before its onset, and when things happened."""

    frames: list[np.ndarray] = field(default_factory=list)
    """Pre-roll and every frame since the onset: the start of the person's next utterance."""
    onset_at_ms: float = 0.0
    """Monotonic time of the first voiced frame (when it was captured), milliseconds."""
    paused_at_ms: float = 0.0
    """Monotonic time at which the voice was told to fade out, milliseconds."""
    noises: int = 0
    """Overlaps before this one that turned out to be noise (the voice resumed)."""


class BargeInWatch:
    """Reads an echo-free source while the robot speaks; returns the first confirmed barge-in."""

    def __init__(self, source: AudioSource, vad: VoiceDetector, pre_roll_ms: int = 300) -> None:
        self.source, self.vad = source, vad
        self.pre_roll_frames = max(1, pre_roll_ms // FRAME_MS)
        self._recent: deque[np.ndarray] = deque(maxlen=self.pre_roll_frames)
        self._overlap: Overlap | None = None

    def heard(self) -> list[np.ndarray]:
        """The latest pre-roll and any unconfirmed overlap: what the next listen must not miss."""
        return [*self._recent, *(self._overlap.frames if self._overlap else [])]

    async def watch(self, pause: Callable[[], None], resume: Callable[[], None]) -> Overlap:
        """Until a barge-in is confirmed (cancel the task to stop watching): pause/resume the voice meanwhile."""
        frames = self.source.frames()
        try:
            return await self._watch(frames, pause, resume)
        finally:
            aclose = getattr(frames, "aclose", None)
            if aclose is not None:
                await aclose()

    async def _watch(self, frames: AsyncIterator[np.ndarray], pause: Callable[[], None],
                     resume: Callable[[], None]) -> Overlap:
        """The state machine over the frames: quiet → overlapping → confirmed, or back to quiet."""
        recent = self._recent
        noises = voiced_ms = silent_ms = 0
        async for frame in frames:
            voiced = self.vad.is_speech(frame)
            overlap = self._overlap
            if overlap is None:
                if not voiced:
                    recent.append(frame)
                    continue
                overlap = self._overlap = Overlap(frames=list(recent), onset_at_ms=now_ms() - FRAME_MS,
                                                  noises=noises)
                recent.clear()
                voiced_ms = silent_ms = 0
            overlap.frames.append(frame)
            voiced_ms, silent_ms = (voiced_ms + FRAME_MS, 0) if voiced else (voiced_ms, silent_ms + FRAME_MS)
            if voiced_ms >= PAUSE_AFTER_MS and not overlap.paused_at_ms:
                overlap.paused_at_ms = now_ms()
                pause()
            if voiced_ms >= CONFIRM_MS:
                self._overlap = None
                return overlap
            if silent_ms >= NOISE_GAP_MS:
                if overlap.paused_at_ms:
                    resume()
                noises += 1
                recent.extend(overlap.frames[-self.pre_roll_frames:])
                self._overlap = None
        raise EOFError("the microphone ended while the robot was speaking")
