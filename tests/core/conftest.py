"""Fixtures shared by the turn-loop tests."""

from __future__ import annotations

import pytest

from botson.config import VoiceConfig
from botson.profile import load_profile
from botson.voice.base import TextToSpeech
from botson.voice.tts import make_tts


@pytest.fixture(scope="module")
def espeak() -> TextToSpeech:
    """The robot's voice in these tests: espeak-ng, fast and the same in every process."""
    return make_tts(VoiceConfig(tts="espeak"), load_profile("paper"))
