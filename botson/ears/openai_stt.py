"""Any OpenAI-compatible /audio/transcriptions endpoint (OpenAI, a local whisper server, vLLM...)."""

from __future__ import annotations

import os

from botson.audio import SPEECH_RATE_HZ, Audio, wav_bytes
from botson.config import EarsConfig
from botson.ears.google import RecognitionError

DEFAULT_BASE_URL = "https://api.openai.com/v1"


class OpenAISTT:
    """POSTs a WAV to {base_url}/audio/transcriptions and reads back the text."""

    name = "openai"

    def __init__(self, base_url: str = "", model: str = "whisper-1", api_key: str = "", language: str = "en",
                 timeout_s: float = 10.0) -> None:
        import httpx

        self.url = (base_url or DEFAULT_BASE_URL).rstrip("/") + "/audio/transcriptions"
        self.model, self.language = model, language
        headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
        self._client = httpx.Client(timeout=timeout_s, headers=headers)

    @classmethod
    def from_config(cls, config: EarsConfig) -> OpenAISTT:
        """From the ears section; the key comes from the environment variable it names."""
        return cls(config.openai_base_url, config.openai_model, os.environ.get(config.openai_api_key_env, ""),
                   config.language, config.stt_timeout_s)

    def transcribe(self, audio: Audio) -> str:
        """The server's transcript; RecognitionError naming the URL when the call fails."""
        import httpx

        files = {"file": ("speech.wav", wav_bytes(audio.resampled(SPEECH_RATE_HZ)), "audio/wav")}
        data = {"model": self.model, "language": self.language, "response_format": "json"}
        try:
            response = self._client.post(self.url, files=files, data=data)
            response.raise_for_status()
            text = response.json().get("text", "")
        except (httpx.HTTPError, ValueError, AttributeError) as exc:
            raise RecognitionError(f"transcription at {self.url} failed: {exc}") from None
        return " ".join(str(text).split())
