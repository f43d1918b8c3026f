"""The OpenAI-compatible /audio/speech engine against a local fake server."""

from __future__ import annotations

import io
import json
import wave
from collections.abc import Iterator

import numpy as np
import pytest
from ears.fake_http import FakeSpeechServer

from botson.config import VoiceConfig
from botson.events import AudioStarted, Event, StageError
from botson.profile import load_profile
from botson.voice.openai_tts import OpenAITTS, SynthesisError, decode_speech
from botson.voice.speakers import RecordingSpeaker
from botson.voice.speech import SentenceVoice
from botson.voice.tts import make_tts


def _wav(duration_ms: int, rate_hz: int = 24000, frames_claimed: int | None = None) -> bytes:
    """A 16-bit mono WAV of a tone; frames_claimed fakes a streamed header."""
    t = np.arange(rate_hz * duration_ms // 1000) / rate_hz
    samples = (8000 * np.sin(2 * np.pi * 300 * t)).astype("<i2")
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate_hz)
        out.writeframes(samples.tobytes())
    data = bytearray(buffer.getvalue())
    if frames_claimed is not None:
        data[40:44] = (0xFFFFFFFF).to_bytes(4, "little")
    return bytes(data)


@pytest.fixture
def server() -> Iterator[FakeSpeechServer]:
    """A local stand-in for the speech API."""
    fake = FakeSpeechServer()
    fake.url = fake.start()  # type: ignore[attr-defined]
    yield fake
    fake.stop()


def _tts(server: FakeSpeechServer, monkeypatch: pytest.MonkeyPatch) -> OpenAITTS:
    """The engine built from config, pointed at the fake server."""
    monkeypatch.setenv("BOTSON_TEST_TTS_KEY", "sk-voice")
    config = VoiceConfig(tts="openai", openai_base_url=f"{server.url}/v1", openai_voice="nova",  # type: ignore[attr-defined]
                         openai_api_key_env="BOTSON_TEST_TTS_KEY", tts_timeout_s=5)
    tts = make_tts(config, load_profile("botson"))
    assert isinstance(tts, OpenAITTS)
    return tts


def test_openai_speech_request_and_wav_reply(server: FakeSpeechServer, monkeypatch: pytest.MonkeyPatch) -> None:
    server.reply_bytes(_wav(800), "audio/wav")
    audio = _tts(server, monkeypatch).synthesize("Hello **there** 🎉")
    assert audio.sample_rate_hz == 24000 and audio.duration_ms == pytest.approx(800, abs=5)
    request = server.received[0]
    assert request.path == "/v1/audio/speech"
    assert request.headers["Authorization"] == "Bearer sk-voice"
    body = json.loads(request.body)
    assert body == {"model": "tts-1", "voice": "nova", "input": "Hello there", "response_format": "wav"}


def test_streamed_wav_header_and_raw_pcm_decode() -> None:
    assert decode_speech(_wav(500, frames_claimed=-1), "audio/wav").duration_ms == pytest.approx(500, abs=5)
    pcm = np.zeros(2400, "<i2").tobytes()
    assert decode_speech(pcm, "audio/pcm").duration_ms == pytest.approx(100)
    with pytest.raises(SynthesisError, match="text/html"):
        decode_speech(b"<html>", "text/html")


def test_empty_text_makes_no_request(server: FakeSpeechServer, monkeypatch: pytest.MonkeyPatch) -> None:
    assert len(_tts(server, monkeypatch).synthesize("  🙂 ").samples) == 0
    assert server.received == []


async def test_server_failure_is_reported_and_the_voice_goes_on(server: FakeSpeechServer,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    server.fail(503)
    events: list[Event] = []
    speaker = RecordingSpeaker(realtime=False)
    report = await SentenceVoice(_tts(server, monkeypatch), speaker, events.append).say(
        "First sentence here. Second sentence here.")
    errors = [e for e in events if isinstance(e, StageError)]
    assert len(errors) == 2 and "503" in errors[0].message and "/audio/speech" in errors[0].message
    assert not any(isinstance(e, AudioStarted) for e in events) and speaker.played() == []
    assert report.first_audio_ms is None
