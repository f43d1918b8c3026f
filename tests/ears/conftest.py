"""Shared audio for the ears tests: speech from the real synthesizers, noise and clicks."""

from __future__ import annotations

import functools

import pytest

from botson.audio import SPEECH_RATE_HZ, Audio


@functools.cache
def _espeak_speech(text: str) -> Audio:
    """espeak-ng speech at 16 kHz (fast, deterministic), trimmed so its length is the speech's."""
    from botson.ears.testset import trim_silence
    from botson.voice.tts import EspeakTTS

    return trim_silence(EspeakTTS("en-us", 160, 50).synthesize(text).resampled(SPEECH_RATE_HZ))


@pytest.fixture
def speech() -> Audio:
    """About two seconds of a clear sentence."""
    return _espeak_speech("Hello robot, please tell me the time.")


@pytest.fixture
def speech_second() -> Audio:
    """A second sentence, for pauses between phrases."""
    return _espeak_speech("And then play some music for me.")


@pytest.fixture(scope="session")
def whisper():  # type: ignore[no-untyped-def]
    """The real faster-whisper engine (bundled tiny.en), loaded once for the session."""
    from botson.config import EarsConfig
    from botson.ears.stt import WhisperSTT, make_stt

    stt = make_stt(EarsConfig())
    assert isinstance(stt, WhisperSTT)
    return stt


@pytest.fixture
def fake_server():  # type: ignore[no-untyped-def]
    """A local stand-in for a cloud speech API."""
    from .fake_http import FakeSpeechServer

    server = FakeSpeechServer()
    server.url = server.start()  # type: ignore[attr-defined]
    yield server
    server.stop()
