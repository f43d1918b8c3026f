"""What the ears promise the turn loop: a source of audio frames, an endpointer, a recogniser."""

from __future__ import annotations

from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from botson.audio import Audio

FRAME_MS = 20
"""Length of one audio frame from a source, milliseconds (webrtcvad takes 10, 20 or 30)."""


class AudioSource(Protocol):
    """Microphone-like source of 16 kHz mono int16 frames of FRAME_MS each."""

    name: str

    def frames(self) -> AsyncIterator[np.ndarray]:
        """Frames as they arrive; ends when the source is exhausted or closed."""
        ...

    def mute(self, muted: bool) -> None:
        """While muted, frames are silence (the robot must not hear itself)."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...


@dataclass(frozen=True)
class Utterance:
    """One person's turn of speech, as cut out by the endpointer."""

    audio: Audio
    """The speech with its pre-roll, 16 kHz mono."""
    start_audio_ms: float
    """Where speech started in the source's audio, milliseconds."""
    end_audio_ms: float
    """Where the last voiced frame ended in the source's audio, milliseconds."""
    speech_end_at_ms: float
    """Monotonic time (events.now_ms) at which the last voiced frame arrived."""
    detected_at_ms: float
    """Monotonic time at which the endpointer decided the turn was over."""
    end_detected_audio_ms: float = 0.0
    """Where in the source's audio the endpointer decided the turn was over, milliseconds."""
    turn_probability: float | None = None
    """The turn model's P(turn complete) at the last pause (None: no model, or not asked)."""
    end_tone: str | None = None
    """How the pitch ended before the last pause: 'fallen', 'level', 'risen' (None: not read)."""


class SpeechToText(Protocol):
    """Audio to text; blocking (the turn loop runs it in a thread)."""

    name: str

    def transcribe(self, audio: Audio) -> str:
        """The words in the audio, '' when there are none."""
        ...
