"""Model faults, end to end: the robot on the reference model that misbehaves, a healthy backup as fallback.

Each test checks what the person hears (the sentences that started playing),
and what the record keeps (the turn row in the SQLite log).
"""

from __future__ import annotations

from pathlib import Path

from botson.brain.brain import APOLOGY_TEXT
from botson.reliability.faults import FaultServer
from botson.reliability.rig import Rig, start_rig

BACKUP_REPLY = "Hello there! It is lovely to meet you."
"""The start of the reference model's answer to a greeting (the backup is the same model)."""


def last_turn(rig: Rig) -> dict:
    """The newest turn row in the log."""
    return rig.recorder.turns()[-1]


def answered_by_backup(rig: Rig, turn: int) -> bool:
    """The person heard the backup model's reply, and the log says the backup gave it.

    A repeated question may hear less of it: a sentence said in an earlier reply is not said again
    (when all of it was said before, the brain says a fresh acknowledgement instead)."""
    heard = " ".join(rig.heard(turn))
    fresh = "said a fresh acknowledgement instead of a repeat" in last_turn(rig)["repaired"]
    said = bool(heard) and (heard.startswith(BACKUP_REPLY) or BACKUP_REPLY.startswith(heard) or fresh)
    return said and last_turn(rig)["model"].startswith("openai:backup")


async def test_endpoint_down_from_the_start_every_turn_is_answered_by_the_fallback(rig: Rig) -> None:
    rig.server.stop()  # nothing listens on the model's port any more
    for turn in (1, 2):
        await rig.say("Hello, how are you?")
        assert answered_by_backup(rig, turn)
        assert any("cannot connect" in note for note in last_turn(rig)["repaired"])
    assert len(rig.recorder.turns()) == 2


async def test_connection_dropped_mid_reply_before_a_sentence_ended(rig: Rig) -> None:
    rig.server.fail_next("drop")
    await rig.say("Hello, how are you?")
    assert answered_by_backup(rig, 1)
    assert any("broke mid-reply" in note for note in last_turn(rig)["repaired"])


async def test_429_with_retry_after_is_waited_for_then_the_model_answers(rig: Rig) -> None:
    rig.server.fail_next("http429")
    await rig.say("Hello, how are you?")
    assert " ".join(rig.heard(1)).startswith(BACKUP_REPLY)
    assert last_turn(rig)["model"].startswith("openai:botson-reference")
    assert rig.server.met == ["http429"] and len(rig.server.requests) == 1  # the retry was served
    assert any("retried after 429 rate limited" in note for note in last_turn(rig)["repaired"])  # and recorded


async def test_429_asking_for_a_long_wait_goes_to_the_fallback_at_once(tmp_path: Path) -> None:
    rig = await start_rig(tmp_path, server=FaultServer(retry_after_s=120))
    try:
        rig.server.fail_next("http429")
        await rig.say("Hello, how are you?")
        assert answered_by_backup(rig, 1)
        assert any("429" in note for note in last_turn(rig)["repaired"])
    finally:
        await rig.close()


async def test_one_500_is_retried_and_a_lasting_one_goes_to_the_fallback(rig: Rig) -> None:
    rig.server.fail_next("http500")
    await rig.say("Hello, how are you?")
    assert last_turn(rig)["model"].startswith("openai:botson-reference")
    assert any("retried after 500 server error" in note for note in last_turn(rig)["repaired"])
    rig.server.fail_next("http500", times=10)
    await rig.say("Hello again!")
    assert answered_by_backup(rig, 2)
    assert any("500 server error" in note for note in last_turn(rig)["repaired"])


async def test_a_stream_that_stalls_after_a_sentence_keeps_that_sentence(rig: Rig) -> None:
    rig.server.fail_next("stall")
    await rig.say("Hello, how are you?")
    assert rig.heard(1) == ["Here is the first sentence."]
    turn = last_turn(rig)
    assert turn["reply"] == "Here is the first sentence."
    assert any("timed out" in note for note in turn["repaired"])


async def test_a_stream_that_stalls_before_any_token_is_not_retried(rig: Rig) -> None:
    rig.server.fail_next("stall_start", times=5)
    await rig.say("Hello, how are you?")
    assert answered_by_backup(rig, 1)
    assert rig.server.met == ["stall_start"]  # one wait of stall_timeout_s, not three


async def test_output_that_is_not_the_schema_is_still_spoken(rig: Rig) -> None:
    rig.server.fail_next("garbage")
    result = await rig.say("Hello, how are you?")
    assert rig.heard(1) and result.sentiment in rig.robot.profile.sentiment_names
    assert last_turn(rig)["repaired"]  # the log says what was repaired


async def test_an_endless_reply_is_cut_and_the_turn_ends(rig: Rig) -> None:
    rig.server.fail_next("endless")
    await rig.say("Sing me a song")
    assert rig.heard(1) == ["Let us sing."]
    assert any("cut at" in note for note in last_turn(rig)["repaired"])
    await rig.say("Hello, how are you?")  # the next turn is normal
    assert " ".join(rig.heard(2)).startswith(BACKUP_REPLY)


async def test_a_reply_in_a_script_the_voice_cannot_read_goes_to_the_fallback(rig: Rig) -> None:
    rig.server.fail_next("wrong_language")
    await rig.say("Hello, how are you?")
    assert answered_by_backup(rig, 1)
    assert any("not in a script the voice reads" in note for note in last_turn(rig)["repaired"])


async def test_a_refused_key_names_the_variable_and_the_fallback_answers(rig: Rig) -> None:
    rig.server.fail_next("refuse_key")
    await rig.say("Hello, how are you?")
    assert answered_by_backup(rig, 1)
    assert any("401" in note and "OPENAI_API_KEY" in note for note in last_turn(rig)["repaired"])


async def test_with_no_fallback_every_failure_is_an_apology(tmp_path: Path) -> None:
    rig = await start_rig(tmp_path, fallback="none")
    try:
        rig.server.fail_next("refuse_key")
        result = await rig.say("Hello, how are you?")
        assert rig.heard(1) == [APOLOGY_TEXT]
        assert result.sentiment == rig.robot.profile.fallback_sentiment
        assert last_turn(rig)["model"] == "apology"
    finally:
        await rig.close()
