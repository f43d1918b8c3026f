"""Whisper on a window just longer than the utterance: the same words as faster-whisper's 30 s window."""

from __future__ import annotations

import pytest

from botson.audio import Audio
from botson.config import load_config
from botson.ears.metrics import words


@pytest.mark.parametrize("fixture", ["speech", "speech_second"])
def test_short_window_hears_what_the_full_window_hears(whisper, fixture: str,  # type: ignore[no-untyped-def]
                                                       request: pytest.FixtureRequest) -> None:
    speech = Audio.concat([Audio.silence(300), request.getfixturevalue(fixture), Audio.silence(200)])
    assert whisper.short_input
    short = whisper.transcribe(speech)
    full = _heard_with(whisper, speech, "short_input", False, raw=False)
    assert words(short) == words(full)


def _heard_with(whisper, audio: Audio, setting: str, value: bool, raw: bool) -> str:  # type: ignore[no-untyped-def]
    """What the shared recogniser hears with one setting changed (then put back)."""
    before = getattr(whisper, setting)
    setattr(whisper, setting, value)
    try:
        return whisper.transcribe_raw(audio) if raw else whisper.transcribe(audio)
    finally:
        setattr(whisper, setting, before)


def test_the_window_is_a_config_key() -> None:
    assert load_config(overrides={"ears.whisper_short_input": False}).ears.whisper_short_input is False


def test_a_scored_transcript_carries_whisper_s_end_mark_probability(whisper, speech) -> None:  # type: ignore[no-untyped-def]
    from botson.ears.stt import Transcript

    audio = Audio.concat([Audio.silence(300), speech, Audio.silence(200)])
    plain = whisper.transcribe_raw(audio)
    scored = _heard_with(whisper, audio, "score_end_mark", True, raw=True)
    assert isinstance(scored, Transcript) and scored == plain and scored.endswith(".")  # the same words
    assert scored.end_p is not None and 0.0 < scored.end_p <= 1.0 and getattr(plain, "end_p", None) is None


def test_only_tokens_of_sentence_ending_marks_end_a_sentence() -> None:
    from botson.ears.stt import _ends_sentence

    assert [_ends_sentence(t) for t in (".", "\u0120?", "?!", "!")] == [True] * 4
    assert [_ends_sentence(t) for t in ("...", "\u0120...", ",", "\u0120the", "", None)] == [False] * 6
