"""Text cleaning before speech: markup, emoji, other scripts, whitespace."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from botson.voice.text import clean_text


@pytest.mark.parametrize(
    ("raw", "clean"),
    [
        ("**Hello** _there_!", "Hello there !"),
        ("I love it 😍👍", "I love it"),
        ("<speak>Hi</speak> `code`", "Hi code"),
        ("See [the docs](https://x.org/a) now", "See the docs now"),
        ("Café déjà vu", "Café déjà vu"),
        ("Hello 世界 friend", "Hello friend"),
        ("  \n\t ", ""),
        ("🤖", ""),
        ("...!?", ""),
    ],
)
def test_clean_text(raw: str, clean: str) -> None:
    assert clean_text(raw) == clean


@given(st.text())
def test_clean_text_never_crashes_and_is_tidy(raw: str) -> None:
    out = clean_text(raw)
    assert out == out.strip()
    assert "  " not in out
    assert out == "" or any(ch.isalnum() for ch in out)
