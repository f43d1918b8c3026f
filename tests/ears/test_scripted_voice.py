"""The ears-level evaluation's robot voice: pause fades out and holds the place, resume goes on, stop is for good."""

from __future__ import annotations

import numpy as np

from botson.ears.scripted_voice import ScriptedVoice
from botson.voice.speakers import FADE_MS

BLOCK = 320  # 20 ms at 16 kHz


def _voice() -> ScriptedVoice:
    """A 1 s reply of a constant level starting at 100 ms (samples numbered 1..16000 to see where it is)."""
    return ScriptedVoice(np.arange(1, 16001, dtype=np.float64), start_ms=100.0)


def test_nothing_plays_before_the_start_and_the_reply_plays_in_order() -> None:
    voice = _voice()
    assert not voice.block(80.0, BLOCK).any()
    assert voice.block(100.0, BLOCK)[0] == 1 and voice.block(120.0, BLOCK)[0] == BLOCK + 1


def test_pause_fades_out_over_the_fade_then_silence_and_resume_goes_on_from_the_fade_start() -> None:
    voice = _voice()
    voice.block(100.0, BLOCK)
    voice.pause()
    faded = voice.block(120.0, BLOCK)
    fade = FADE_MS * 16
    assert faded[0] == BLOCK + 1 and faded[fade - 1] < faded[0] * 0.1 and not faded[fade:].any()
    assert voice.silent_at_ms == 120.0 + FADE_MS
    assert not voice.block(140.0, BLOCK).any() and voice.pauses == 1
    voice.resume()
    assert voice.block(160.0, BLOCK)[0] == BLOCK + 1  # where the fade began: nothing the person missed is skipped


def test_stop_after_a_pause_keeps_the_pause_silence_and_the_reply_is_over() -> None:
    voice = _voice()
    voice.block(100.0, BLOCK)
    voice.pause()
    voice.block(120.0, BLOCK)
    voice.stop()
    voice.resume()  # a stopped reply never resumes
    assert not voice.block(140.0, BLOCK).any()
    assert voice.over and voice.silent_at_ms == 120.0 + FADE_MS
