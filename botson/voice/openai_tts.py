"""Any OpenAI-compatible /audio/speech endpoint (OpenAI, a local piper or kokoro server, ...)."""

from __future__ import annotations

import io
import os
import wave

import numpy as np

from botson.audio import Audio
from botson.config import VoiceConfig
from botson.errors import BotsonError
from botson.voice.text import clean_text

DEFAULT_BASE_URL = "https://api.openai.com/v1"
PCM_RATE_HZ = 24000
"""OpenAI's raw 'pcm' format: 24 kHz 16-bit mono."""
MAX_INPUT_CHARS = 4096
"""OpenAI refuses longer input; longer text is sent in pieces."""


class SynthesisError(BotsonError):
    """A network synthesizer failed (no connection, bad key, bad reply)."""


def decode_speech(data: bytes, content_type: str) -> Audio:
    """A WAV reply (header length may be unknown when streamed), or raw 24 kHz PCM."""
    if data[:4] == b"RIFF":
        with wave.open(io.BytesIO(data), "rb") as wav:
            rate, width, channels = wav.getframerate(), wav.getsampwidth(), wav.getnchannels()
            raw = wav.readframes(wav.getnframes())
        if width != 2:
            raise SynthesisError(f"speech reply is {8 * width}-bit WAV; expected 16-bit")
        samples = np.frombuffer(raw[: len(raw) - len(raw) % (2 * channels)], "<i2")
        if channels > 1:
            samples = samples.reshape(-1, channels).mean(axis=1)
        return Audio(samples.astype(np.int16), rate)
    if "pcm" in content_type or "octet-stream" in content_type:
        return Audio(np.frombuffer(data[: len(data) - len(data) % 2], "<i2").astype(np.int16), PCM_RATE_HZ)
    raise SynthesisError(f"speech reply is {content_type or 'unknown'}, not WAV or PCM audio")


class OpenAITTS:
    """POSTs {model, voice, input} to {base_url}/audio/speech and asks for WAV back."""

    name = "openai"

    def __init__(self, base_url: str = "", model: str = "tts-1", voice: str = "alloy", api_key: str = "",
                 timeout_s: float = 20.0) -> None:
        import httpx

        self.url = (base_url or DEFAULT_BASE_URL).rstrip("/") + "/audio/speech"
        self.model, self.voice = model, voice
        headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
        self._client = httpx.Client(timeout=timeout_s, headers=headers)

    @classmethod
    def from_config(cls, config: VoiceConfig) -> OpenAITTS:
        """From the voice section; the key comes from the environment variable it names."""
        return cls(config.openai_base_url, config.openai_model, config.openai_voice,
                   os.environ.get(config.openai_api_key_env, ""), config.tts_timeout_s)

    def synthesize(self, text: str) -> Audio:
        """Speech for the cleaned text; SynthesisError naming the URL when the call fails."""
        text = clean_text(text)
        if not text:
            return Audio(np.zeros(0, np.int16), PCM_RATE_HZ)
        pieces = [text[i : i + MAX_INPUT_CHARS] for i in range(0, len(text), MAX_INPUT_CHARS)]
        return Audio.concat([self._one(piece) for piece in pieces])

    def _one(self, text: str) -> Audio:
        """One request."""
        import httpx

        payload = {"model": self.model, "voice": self.voice, "input": text, "response_format": "wav"}
        try:
            response = self._client.post(self.url, json=payload)
            response.raise_for_status()
            return decode_speech(response.content, response.headers.get("content-type", ""))
        except (httpx.HTTPError, wave.Error, EOFError) as exc:
            raise SynthesisError(f"speech at {self.url} failed: {exc}") from None
