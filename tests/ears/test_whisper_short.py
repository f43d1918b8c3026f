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
    whisper.short_input = False
    try:
        full = whisper.transcribe(speech)
    finally:
        whisper.short_input = True
    assert words(short) == words(full)


def test_the_window_is_a_config_key() -> None:
    assert load_config(overrides={"ears.whisper_short_input": False}).ears.whisper_short_input is False
