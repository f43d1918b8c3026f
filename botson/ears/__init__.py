"""The ears: audio sources, the endpointer that hears the end of a turn, and speech-to-text."""

from __future__ import annotations

from botson.config import EarsConfig
from botson.ears.base import AudioSource


def make_source(config: EarsConfig, wav: str | None = None, realtime: bool = True) -> AudioSource:
    """A WAV source when wav is given, else the microphone named by ears.mic."""
    from botson.ears.sources import SoundDeviceMic, WavSource

    if wav:
        return WavSource(wav, realtime=realtime)
    return SoundDeviceMic(config.mic)
