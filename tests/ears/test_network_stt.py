"""Google (speech_recognition) and OpenAI-compatible recognisers against a local fake server."""

from __future__ import annotations

import io
import wave

import pytest

from botson.audio import Audio
from botson.config import EarsConfig
from botson.ears.google import GoogleSTT, RecognitionError
from botson.ears.openai_stt import OpenAISTT
from botson.ears.stt import make_stt

from .fake_http import FakeSpeechServer

GOOGLE_REPLY = (
    '{"result":[]}\n'
    '{"result":[{"alternative":[{"transcript":"hello robot","confidence":0.9},'
    '{"transcript":"hello rowboat"}],"final":true}],"result_index":0}\n'
)


def _google(server: FakeSpeechServer) -> GoogleSTT:
    """A Google recogniser pointed at the fake server."""
    stt = make_stt(EarsConfig(stt="google", google_endpoint=f"{server.url}/speech-api/v2/recognize",  # type: ignore[attr-defined]
                              stt_timeout_s=5))
    assert isinstance(stt, GoogleSTT)
    return stt


def test_google_sends_flac_and_reads_the_best_transcript(fake_server: FakeSpeechServer, speech: Audio) -> None:
    fake_server.reply_text(GOOGLE_REPLY)
    assert _google(fake_server).transcribe(speech) == "hello robot"
    request = fake_server.received[0]
    assert request.body.startswith(b"fLaC")
    assert "rate=16000" in request.headers["Content-Type"]
    assert "lang=en-US" in request.path


def test_google_hearing_nothing_is_empty_text(fake_server: FakeSpeechServer, speech: Audio) -> None:
    fake_server.reply_text('{"result":[]}\n')
    assert _google(fake_server).transcribe(speech) == ""


def test_google_server_error_is_a_clear_error(fake_server: FakeSpeechServer, speech: Audio) -> None:
    fake_server.fail(500)
    with pytest.raises(RecognitionError, match="google speech"):
        _google(fake_server).transcribe(speech)


def test_google_unreachable_is_a_clear_error(speech: Audio) -> None:
    stt = GoogleSTT(endpoint="http://127.0.0.1:9/recognize", timeout_s=2)
    with pytest.raises(RecognitionError, match="127.0.0.1:9"):
        stt.transcribe(speech)


def test_openai_posts_a_wav_with_model_and_key(fake_server: FakeSpeechServer, speech: Audio,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("BOTSON_TEST_STT_KEY", "sk-test-123")
    fake_server.reply_json({"text": "  hello   robot  "})
    config = EarsConfig(stt="openai", openai_base_url=f"{fake_server.url}/v1", openai_model="whisper-large",  # type: ignore[attr-defined]
                        openai_api_key_env="BOTSON_TEST_STT_KEY")
    stt = make_stt(config)
    assert isinstance(stt, OpenAISTT)
    assert stt.transcribe(speech) == "hello robot"
    request = fake_server.received[0]
    assert request.path == "/v1/audio/transcriptions"
    assert request.headers["Authorization"] == "Bearer sk-test-123"
    assert b'name="model"' in request.body and b"whisper-large" in request.body
    wav_start = request.body.index(b"RIFF")
    with wave.open(io.BytesIO(request.body[wav_start:]), "rb") as wav:
        assert wav.getframerate() == 16000 and wav.getnchannels() == 1


def test_openai_bad_reply_is_a_clear_error(fake_server: FakeSpeechServer, speech: Audio) -> None:
    fake_server.reply_text("not json at all", content_type="text/plain")
    stt = OpenAISTT(base_url=fake_server.url)  # type: ignore[attr-defined]
    with pytest.raises(RecognitionError, match="audio/transcriptions"):
        stt.transcribe(speech)
    fake_server.fail(401)
    with pytest.raises(RecognitionError, match="401"):
        stt.transcribe(speech)
