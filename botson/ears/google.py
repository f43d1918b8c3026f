"""Google's speech API through the speech_recognition library, as in the paper (needs the network)."""

from __future__ import annotations

import os
import warnings

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.errors import BotsonError, ModelMissingError

DEFAULT_ENDPOINT = "http://www.google.com/speech-api/v2/recognize"


class RecognitionError(BotsonError):
    """A network recogniser failed (no connection, bad key, server error)."""


class GoogleSTT:
    """speech_recognition's recognize_google: FLAC upload, best hypothesis back."""

    name = "google"

    def __init__(self, language: str = "en-US", endpoint: str = "", key_env: str = "GOOGLE_SPEECH_KEY",
                 timeout_s: float = 10.0) -> None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)  # its aifc/audioop imports
                import speech_recognition
        except ImportError:
            raise ModelMissingError("ears.stt = 'google' needs SpeechRecognition: pip install SpeechRecognition") from None
        self._sr = speech_recognition
        self._recognizer = speech_recognition.Recognizer()
        self._recognizer.operation_timeout = timeout_s
        self.language = "en-US" if language == "en" else language
        self.endpoint = endpoint or DEFAULT_ENDPOINT
        self._key = os.environ.get(key_env) or None

    def transcribe(self, audio: Audio) -> str:
        """The best transcript, '' when Google heard no words; RecognitionError when the call fails."""
        pcm = audio.resampled(SPEECH_RATE_HZ).samples.astype("<i2").tobytes()
        data = self._sr.AudioData(pcm, SPEECH_RATE_HZ, 2)
        try:
            text = self._recognizer.recognize_google(data, key=self._key, language=self.language,
                                                     endpoint=self.endpoint)
        except self._sr.UnknownValueError:
            return ""
        except self._sr.RequestError as exc:
            raise RecognitionError(f"google speech ({self.endpoint}): {exc}") from None
        return " ".join(str(text).split())
