"""What the voice promises the turn loop: a synthesizer and a speaker."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from botson.audio import Audio


class TextToSpeech(Protocol):
    """Text to audio; blocking (the turn loop runs it in a thread)."""

    name: str

    def synthesize(self, text: str) -> Audio:
        """Speech for the text (mono int16 at the engine's rate)."""
        ...


class Speaker(Protocol):
    """Plays audio; tells exactly when the first sample went out."""

    name: str

    async def play(self, audio: Audio, on_start: Callable[[], None] | None = None) -> bool:
        """Play to the end or until stop(); on_start() fires at the first sample. True if not stopped."""
        ...

    def stop(self) -> None:
        """Stop the current playback now (barge-in)."""
        ...

    def close(self) -> None:
        """Release the device."""
        ...
