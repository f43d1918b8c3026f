"""Shared audio for the ears tests: speech from the real synthesizers, noise and clicks."""

from __future__ import annotations

import functools

import pytest

from botson.audio import SPEECH_RATE_HZ, Audio


@functools.cache
def _espeak_speech(text: str) -> Audio:
    """espeak-ng speech at 16 kHz (fast, deterministic)."""
    from botson.voice.tts import EspeakTTS

    return EspeakTTS("en-us", 160, 50).synthesize(text).resampled(SPEECH_RATE_HZ)


@pytest.fixture
def speech() -> Audio:
    """About two seconds of a clear sentence."""
    return _espeak_speech("Hello robot, please tell me the time.")


@pytest.fixture
def speech_second() -> Audio:
    """A second sentence, for pauses between phrases."""
    return _espeak_speech("And then play some music for me.")
