"""Speech and a recogniser for the turn-loop tests: espeak-ng audio (the same in every process) and an STT
that names an utterance by its length, so a test knows which half of a sentence the robot heard."""

from __future__ import annotations

import functools

from botson.audio import SPEECH_RATE_HZ, Audio


@functools.cache
def espeak_speech(text: str) -> Audio:
    """espeak-ng speech at 16 kHz, trimmed to the speech."""
    from botson.ears.testset import trim_silence
    from botson.voice.tts import EspeakTTS

    return trim_silence(EspeakTTS("en-us", 160, 50).synthesize(text).resampled(SPEECH_RATE_HZ))


class LengthSTT:
    """Up to split_ms of audio it hears `first`, longer `whole`; notes each length it was given."""

    name = "length"

    def __init__(self, split_ms: float, first: str, whole: str) -> None:
        self.split_ms, self.first, self.whole = split_ms, first, whole
        self.heard_ms: list[float] = []

    def transcribe(self, audio: Audio) -> str:
        """`first` or `whole` by duration."""
        self.heard_ms.append(audio.duration_ms)
        return self.first if audio.duration_ms <= self.split_ms else self.whole
