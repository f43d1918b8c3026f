"""heard_duplex's outcomes: what a person hears of a paused or a finished item, from the turns' results and events."""

from __future__ import annotations

from botson.conversation.heard_duplex import finished_outcome, paused_outcome, summary
from botson.conversation.result import TurnResult
from botson.ears.testset import Item
from botson.events import AudioStarted, ReplyInterrupted, TurnRejoined

PAUSED = Item("p", "espeak", "I want to learn how to dance.", [(600.0, 1370.0), (2160.0, 3380.0)], 4000.0, {})
FINISHED = Item("f", "espeak", "How are you today?", [(600.0, 1800.0)], 2500.0, {})


def test_a_false_start_then_the_whole_sentence_is_a_rejoin_with_what_was_heard() -> None:
    first = TurnResult(1, "I want to learn.", reply="Oh, that", interrupted=True, rejoined=True)
    second = TurnResult(2, "I want to learn how to dance.", reply="Dancing!")
    events = [AudioStarted(turn=1, at_ms=2000.0), TurnRejoined(turn=1, at_ms=2500.0, after_end_ms=900.0, heard_ms=260.0),
              ReplyInterrupted(turn=1, at_ms=2600.0), AudioStarted(turn=2, at_ms=5000.0)]
    row = paused_outcome(PAUSED, first, second, events, speech_end_ms=3380.0)
    assert (row.outcome, row.heard_ms, row.after_end_ms, row.wrong_reply_ms) == ("rejoined", 260.0, 900.0, 600.0)


def test_an_answer_to_the_first_half_is_a_split_and_a_whole_one_is_not() -> None:
    remind = Item("r", "piper", "Could you please remind me about the meeting?", [(600.0, 1220.0), (1880.0, 3120.0)],
                  3800.0, {})
    half = TurnResult(1, "Could you please?", reply="Of course.")
    assert paused_outcome(remind, half, None, [], 3120.0).outcome == "split, not repaired"
    whole = TurnResult(1, "I want to learn how to dance.", reply="Dancing!")
    assert paused_outcome(PAUSED, whole, None, [AudioStarted(turn=1, at_ms=4000.0)], 3380.0).outcome == "not split"


def test_a_new_sentence_after_a_finished_one_is_a_new_turn_even_with_a_word_misheard() -> None:
    first = TurnResult(1, "How are you today?", reply="Fine", interrupted=True)
    follow = "Sorry, what time is it now?"
    misheard = TurnResult(2, "Sorry, what time is it, how?")
    assert finished_outcome(FINISHED, follow, first, misheard, []).outcome == "new turn"
    joined = TurnResult(2, "How are you today? Sorry, what time is it now?")
    rejoined = [AudioStarted(turn=1, at_ms=1.0), TurnRejoined(turn=1, at_ms=2.0, after_end_ms=900.0, heard_ms=260.0)]
    assert finished_outcome(FINISHED, follow, first, joined, rejoined).outcome == "false rejoin"


def test_a_new_sentence_joined_after_an_unheard_reply_is_a_false_join_and_one_answered_alone_counts() -> None:
    unheard = TurnResult(1, "How are you today?", reply="", interrupted=True)
    follow = "Sorry, what time is it now?"
    joined = TurnResult(2, "How are you today? Sorry, what time is it now?")
    row = finished_outcome(FINISHED, follow, unheard, joined, [AudioStarted(turn=1, at_ms=1.0)])
    assert (row.outcome, row.unheard) == ("false join", True)
    alone = finished_outcome(FINISHED, follow, unheard, TurnResult(2, follow), [AudioStarted(turn=1, at_ms=1.0)])
    assert (alone.outcome, alone.unheard) == ("new turn", True)
    assert summary([row, alone])["finished_false_joins"] == 1
    assert summary([row, alone])["finished_unheard_new_turns"] == 1
