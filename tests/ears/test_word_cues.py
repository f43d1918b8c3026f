"""Questions and openers in the pause transcript, the final rise of the pitch, and what the decision does with them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from botson.ears.end_of_turn import ANSWER, OPENER, QUESTION, TurnPolicy, word_cues
from botson.ears.prosody import Contour, Tone, contour, octave_fixed, tone
from botson.ears.transcript import complete_question, only_opener
from botson.ears.turn import Verdict

RATE = 16000
LEVEL = Contour(end_st=0.2, slope_st_per_s=0.0, pitched_ms=600.0)
FALLEN = Contour(end_st=-3.0, slope_st_per_s=-20.0, pitched_ms=600.0)
POLICY = TurnPolicy(end_silence_ms=1200)


@pytest.mark.parametrize(("text", "whole"), [
    ("Why is the sky blue?", True), ("Do you remember my name?", True), ("What is your name?", True),
    ("I am stuck on my crossword. What is a five letter word for happy?", True),  # the last sentence counts
    ("How are you?", True),
    ("Could you please?", False),   # 'please' ends the held opening of a request
    ("Why do you?", False),         # 'do you' without its verb
    ("Can you tell me?", False),    # a short yes/no question: the pitch decides
    ("Do you want them?", False),
    ("Why is the sky blue.", False), ("I like the sky?", False),
])
def test_a_whole_question(text: str, whole: bool) -> None:
    assert complete_question(text) is whole


@pytest.mark.parametrize(("text", "opener"), [
    ("Hello Botson.", True), ("Thank you.", True), ("Hey, Botzen.", True),  # a misheard name still counts
    ("Good morning.", True), ("Well.", True), ("Excuse me.", True),
    ("Thank you very much.", False), ("Thanks for that.", False), ("Goodbye Botson.", False), ("Okay.", False),
])
def test_an_opener_said_alone(text: str, opener: bool) -> None:
    assert only_opener(text) is opener


def test_a_short_question_whisper_starts_again_is_not_taken_as_whole() -> None:
    assert word_cues("Why is the sky blue?") == {QUESTION}
    assert word_cues("Who is your best? Who is your") == frozenset()
    assert word_cues("Do you remember my name? Do you remember my") == {QUESTION}  # 5 words: whole
    assert word_cues("Hello Botson!") == {OPENER}
    assert word_cues("No thanks.") == {ANSWER} and word_cues("No, I want the other one.") == frozenset()


@pytest.mark.parametrize(("text", "pitch", "needed_ms"), [
    ("Why is the sky blue?", LEVEL, 200),      # a wh-question ending level is finished
    ("Can you tell me?", LEVEL, 1200),         # a short one is not taken on its words: the level veto stands
    ("I like pizza.", LEVEL, 1200),            # a statement held level still waits
    ("Hello Botson.", FALLEN, 1200),           # after the greeting's comma the person often goes on
    ("Thank you.", None, 1200),
    ("Tell me a joke.", FALLEN, 200),
    ("Yes, please.", LEVEL, 200),              # a short answer said alone: one word's pitch says little
])
def test_the_decision_reads_the_cues(text: str, pitch: Contour | None, needed_ms: int) -> None:
    assert POLICY.silence_needed_ms(None, Verdict.COMPLETE, True, False, pitch, word_cues(text)) == needed_ms


def test_the_cues_can_be_turned_off() -> None:
    off = TurnPolicy(end_silence_ms=1200, question_ends=False, opener_waits=False, answers_end=False)
    assert off.silence_needed_ms(None, Verdict.COMPLETE, True, False, LEVEL, word_cues("Why is the sky blue?")) == 1200
    assert off.silence_needed_ms(None, Verdict.COMPLETE, True, False, FALLEN, word_cues("Hello Botson.")) == 200
    assert off.silence_needed_ms(None, Verdict.COMPLETE, True, False, LEVEL, word_cues("Yes, please.")) == 1200


def test_an_octave_error_is_moved_back_and_a_wild_frame_dropped() -> None:
    track = np.array([0.0, 0.5, 1.0, 12.8, 1.5, 2.0, -20.0, 2.5])
    fixed = octave_fixed(track)
    assert fixed[3] == pytest.approx(0.8) and np.isnan(fixed[6])
    assert np.array_equal(fixed[[0, 1, 2, 4, 5, 7]], track[[0, 1, 2, 4, 5, 7]])


def test_a_dip_then_a_final_rise_reads_risen_with_the_rise_bound() -> None:
    """A yes/no question's end: the pitch dips below the median, then rises 8 st in the last 250 ms."""
    held, dip, rise = int(1.5 * RATE), int(0.2 * RATE), int(0.25 * RATE)
    track = np.concatenate([np.full(held, 150.0), np.linspace(150.0, 125.0, dip), np.linspace(125.0, 200.0, rise)])
    phase = 2 * np.pi * np.cumsum(track) / RATE
    found = contour((0.3 * sum(np.sin(k * phase) / k for k in range(1, 6))).astype(np.float32))
    assert found.rise_st > 4.5
    assert tone(found, final_rise_st=4.5) is Tone.RISEN
    assert tone(found) is tone(replace(found, rise_st=0.0))  # off by default: the end median decides
