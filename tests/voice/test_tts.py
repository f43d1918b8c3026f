"""piper and espeak-ng produce plausible speech; bad text and unknown voices are graceful or clear."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from botson.config import VoiceConfig
from botson.errors import ConfigError
from botson.profile import load_profile
from botson.voice.tts import EspeakTTS, PiperTTS, make_tts

SENTENCE = "Hello, my name is Botson and I am a friendly robot."


@functools.cache
def _piper() -> PiperTTS:
    """One loaded piper voice for the module."""
    return PiperTTS()


def _plausible(duration_ms: float, text: str) -> bool:
    """Speech runs at roughly 100 to 300 words a minute."""
    words = len(text.split())
    return words * 200 <= duration_ms <= words * 600


def test_piper_speaks_at_a_plausible_length() -> None:
    audio = _piper().synthesize(SENTENCE)
    assert audio.sample_rate_hz == 22050
    assert _plausible(audio.duration_ms, SENTENCE)
    assert np.abs(audio.samples).max() > 3000


def test_espeak_speaks_at_a_plausible_length() -> None:
    audio = EspeakTTS("en-us", 160, 40).synthesize(SENTENCE)
    assert _plausible(audio.duration_ms, SENTENCE)
    assert np.abs(audio.samples).max() > 3000


def test_espeak_rate_changes_length() -> None:
    slow = EspeakTTS("en-us", 120, 50).synthesize(SENTENCE)
    fast = EspeakTTS("en-us", 260, 50).synthesize(SENTENCE)
    assert fast.duration_ms < 0.7 * slow.duration_ms


@pytest.mark.parametrize("text", ["", "   \n\t ", "🤖🎉👍", "<b></b> ** __ ``", "你好世界", "مرحبا"])
@pytest.mark.parametrize("engine", ["piper", "espeak"])
def test_nothing_speakable_gives_no_audio(engine: str, text: str) -> None:
    tts = _piper() if engine == "piper" else EspeakTTS()
    assert len(tts.synthesize(text).samples) == 0


@pytest.mark.parametrize("engine", ["piper", "espeak"])
def test_mixed_text_speaks_the_latin_part(engine: str) -> None:
    tts = _piper() if engine == "piper" else EspeakTTS()
    audio = tts.synthesize("**Great** news 🎉! 你好 <i>See</i> [you](http://x.y) soon.")
    assert 800 <= audio.duration_ms <= 6000


def test_espeak_handles_ten_thousand_characters() -> None:
    text = ("The quick brown fox jumps over the lazy dog. " * 250)[:10000]
    audio = EspeakTTS("en-us", 400, 50).synthesize(text)
    assert audio.duration_ms > 60000


def test_profile_picks_the_voice() -> None:
    assert make_tts(VoiceConfig(), load_profile("paper")).name == "espeak"
    assert make_tts(VoiceConfig(tts="espeak"), load_profile("botson")).name == "espeak"


def test_paper_profile_espeak_settings_apply() -> None:
    tts = make_tts(VoiceConfig(), load_profile("paper"))
    assert isinstance(tts, EspeakTTS)
    assert (tts.voice, tts.rate_wpm, tts.pitch) == ("en-us", 160, 40)
    override = make_tts(VoiceConfig(espeak_rate_wpm=220, espeak_pitch=0), load_profile("paper"))
    assert isinstance(override, EspeakTTS) and (override.rate_wpm, override.pitch) == (220, 0)


def test_unknown_espeak_voice_is_one_clear_line() -> None:
    with pytest.raises(ConfigError, match="klingon") as info:
        EspeakTTS("klingon")
    assert "\n" not in str(info.value)
