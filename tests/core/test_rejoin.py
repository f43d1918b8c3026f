"""Rejoining a turn answered too soon (turns/rejoin.py): in full duplex, a person who goes on just after the robot
started is answered for the whole sentence; one who says something new after the window gets a new turn.

A real-time echo-free fake mic (a mic behind a perfect echo canceller), the real VAD and
endpointer, espeak-ng speech for the person and the robot (a paced recording speaker, so
the person's words really arrive while the reply plays). The recogniser names the audio
by its length: it shows which audio was transcribed. The margins are a second or more:
the rejoin window is 3 s, the person goes on 1.6 s after their last word, and the voice
starts some 0.5 s after it (a 400 ms end silence, an instant model).
"""

from __future__ import annotations

import json
from typing import Any

from botson.audio import Audio
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.history import UNANSWERED_NOTE
from botson.brain.scripted import ScriptedBackend
from botson.config import Config, EarsConfig
from botson.conversation import Ears, Robot
from botson.conversation.turns.choose import turn_taking_for
from botson.conversation.turns.full_duplex import FullDuplex
from botson.conversation.turns.rejoin import Unanswered, joins_unheard, rejoins
from botson.ears.endpoint import Endpointer, make_vad
from botson.ears.sources import FakeMic
from botson.events import EventBus
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

from .turn_audio import LengthSTT, espeak_speech

END_SILENCE_MS = 400
PAUSE_MS = 1600
WINDOW_MS = 3000
FIRST, REST, WHOLE = "I want to learn.", "how to dance", "I want to learn how to dance."
FALSE_START = ("Oh, that is a lovely thing to learn. Many people take lessons for years, and some of them go on "
               "to teach others what they know about it.")
ANSWER = "Dancing! Let us start with a waltz."
QUESTION, NEW = "Are we friends?", "Can you tell me a joke instead?"
LONG_WORD = "Pneumonoultramicroscopicsilicovolcanoconiosis."
"""A first sentence of one long word (some 3 s of espeak): a cut in its first half leaves no word heard."""


def _reply(text: str) -> str:
    return json.dumps({"Sentiment": "happy", "Response": text})


def _robot(espeak: Any, backend: ScriptedBackend, stt: Any) -> tuple[Robot, FakeMic, list]:
    """A full-duplex robot with a 3 s rejoin window on a real-time echo-free mic; every event is kept."""
    bus = EventBus()
    events: list = []
    bus.listen(events.append)
    mic = FakeMic(realtime=True, echo_free=True)
    config = Config(ears=EarsConfig(speculative_reply=False, duplex="full", rejoin_within_ms=WINDOW_MS))
    endpointer = Endpointer(make_vad(config.ears), END_SILENCE_MS, 150, 15000, 8000, 300)
    profile = load_profile("botson")
    robot = Robot(config, profile, Brain(profile, [backend]), espeak, RecordingSpeaker(realtime=True),
                  SimBody(bus, seed=1, time_scale=0.05), bus, ears=Ears(mic, endpointer, stt),
                  turn_taking=turn_taking_for(config, profile, mic))
    assert isinstance(robot.turn_taking, FullDuplex)
    return robot, mic, events


def _kinds(events: list) -> list[str]:
    return [e.kind for e in events]


async def test_going_on_just_after_the_voice_started_rejoins_the_turn(espeak: Any) -> None:
    first, rest = espeak_speech(FIRST), espeak_speech(REST)
    # up to the first half's utterance (pre-roll, speech, end silence) and a margin: FIRST; longer: the whole
    stt = LengthSTT(max(first.duration_ms, rest.duration_ms) + 300 + END_SILENCE_MS + 300, FIRST, WHOLE)
    backend = ScriptedBackend().say(_reply(FALSE_START)).say(_reply(ANSWER))
    robot, mic, events = _robot(espeak, backend, stt)
    mic.silence(300)
    mic.play(first)
    mic.silence(PAUSE_MS)  # the reply's voice starts in this pause; the person goes on over its first words
    mic.play(rest)
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted and cut.rejoined
    assert cut.transcript == FIRST and cut.reply and FALSE_START.startswith(cut.reply.rstrip(".,!?"))
    kinds = _kinds(events)
    assert kinds.index("audio_started") < kinds.index("barge_in") < kinds.index("turn_rejoined")
    rejoined = next(e for e in events if e.kind == "turn_rejoined")
    assert 0 < rejoined.heard_ms < PAUSE_MS and 0 < rejoined.after_end_ms <= WINDOW_MS
    assert robot.brain.history.exchanges == [], "the model never sees the false start"
    answer = await robot.hear_and_reply()
    # The first half's audio and the continuation were transcribed as one utterance: the whole sentence.
    assert answer is not None and not answer.interrupted and answer.transcript == WHOLE and answer.reply == ANSWER
    assert stt.heard_ms[-1] >= first.duration_ms + rest.duration_ms
    assert backend.requests[-1][-1]["content"] == WHOLE
    assert not any(FALSE_START[:20] in str(m["content"]) for m in backend.requests[-1])
    assert [u["content"] for u, _ in robot.brain.history.exchanges] == [WHOLE]
    await robot.close()


async def test_something_new_after_the_window_is_a_new_turn(espeak: Any) -> None:
    question, new = espeak_speech("Tell me about Rome."), espeak_speech("Wait, what about Greece instead?")
    stt = LengthSTT(question.duration_ms + 300 + END_SILENCE_MS + 200, "Tell me about Rome.", "What about Greece?")
    long_reply = " ".join([FALSE_START] * 3)
    backend = ScriptedBackend().say(_reply(long_reply)).say(_reply("Greece it is."))
    robot, mic, events = _robot(espeak, backend, stt)
    mic.silence(300)
    mic.play(question)
    mic.silence(WINDOW_MS + 1500)  # the person listens past the window, then cuts in with something new
    mic.play(new)
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted and not cut.rejoined
    assert "barge_in" in _kinds(events) and "turn_rejoined" not in _kinds(events)
    said = json.loads(robot.brain.history.exchanges[0][1]["content"])
    assert said["Response"] == cut.reply, "what the person heard of the reply stays in the history"
    answer = await robot.hear_and_reply()
    assert answer is not None and answer.transcript == "What about Greece?" and answer.reply == "Greece it is."
    assert stt.heard_ms[-1] < question.duration_ms + new.duration_ms, "the new words were transcribed alone"
    assert [u["content"] for u, _ in robot.brain.history.exchanges] == ["Tell me about Rome.", "What about Greece?"]
    await robot.close()


async def test_words_said_while_the_robot_is_still_thinking_join_within_the_window(espeak: Any) -> None:
    first, rest = espeak_speech(FIRST), espeak_speech(REST)
    stt = LengthSTT(max(first.duration_ms, rest.duration_ms) + 300 + END_SILENCE_MS + 300, FIRST, WHOLE)
    slow = ScriptedBackend(chunk_chars=10_000).say(_reply("Too late."), delay_s=PAUSE_MS / 1000 + 4)
    robot, mic, events = _robot(espeak, slow.say(_reply(ANSWER)), stt)
    mic.silence(300)
    mic.play(first)
    mic.silence(PAUSE_MS)  # within the window, before any word of the reply
    mic.play(rest)
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted and cut.reply == "" and not cut.rejoined
    assert "audio_started" not in _kinds(events) and robot.brain.history.exchanges == []
    answer = await robot.hear_and_reply()
    assert answer is not None and answer.transcript == WHOLE and answer.reply == ANSWER
    assert stt.heard_ms[-1] >= first.duration_ms + rest.duration_ms, "the two audios transcribed as one"
    assert [u["content"] for u, _ in robot.brain.history.exchanges] == [WHOLE]
    await robot.close()


def _asked_then_new(espeak: Any, backend: ScriptedBackend) -> tuple[Robot, FakeMic, list, LengthSTT, Audio, Audio]:
    """A robot that will hear QUESTION, and NEW alone or joined to it (NEW's audio is longer than QUESTION's)."""
    question, new = espeak_speech(QUESTION), espeak_speech(NEW)
    stt = LengthSTT(question.duration_ms + 300 + END_SILENCE_MS + 200, QUESTION, NEW)
    robot, mic, events = _robot(espeak, backend, stt)
    mic.silence(300)
    mic.play(question)
    return robot, mic, events, stt, question, new


async def _answered_alone(robot: Robot, stt: LengthSTT, question: Audio, new: Audio) -> None:
    """The next turn is NEW alone; the model is shown QUESTION asked and unanswered before it."""
    answer = await robot.hear_and_reply()
    assert answer is not None and answer.transcript == NEW and answer.reply == "Why did the robot cross the road?"
    assert stt.heard_ms[-1] < question.duration_ms + new.duration_ms, "the new words were transcribed alone"
    history = robot.brain.history.exchanges
    assert [u["content"] for u, _ in history] == [QUESTION, NEW]
    assert json.loads(history[0][1]["content"])["Response"] == "", "the person heard nothing of that reply"
    backend = robot.brain.backends[0]
    assert isinstance(backend, ScriptedBackend)
    shown = [m["content"] for m in backend.requests[-1]]
    assert shown[-3] == QUESTION and shown[-2].endswith(f"|{UNANSWERED_NOTE}") and shown[-1] == NEW


async def test_a_new_sentence_past_the_window_while_the_robot_thinks_is_a_new_turn(espeak: Any) -> None:
    slow = ScriptedBackend(chunk_chars=10_000).say(_reply("Too late."), delay_s=WINDOW_MS / 1000 + 4)
    joke = "Why did the robot cross the road?"
    robot, mic, events, stt, question, new = _asked_then_new(espeak, slow.say(_reply(joke)))
    mic.silence(WINDOW_MS + 1500)  # the reply is not ready yet: the person says something new, past the window
    mic.play(new)
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted and cut.reply == "" and not cut.rejoined
    assert "audio_started" not in _kinds(events)
    await _answered_alone(robot, stt, question, new)
    await robot.close()


async def test_a_new_sentence_past_the_window_under_the_first_word_is_a_new_turn(espeak: Any) -> None:
    """docs/latency.md, session 9 run 6: the reply started late, 306 ms of it went out (no word), and the new
    question 2.5 s after the last word was answered joined with the old one."""
    joke = "Why did the robot cross the road?"
    late = ScriptedBackend(chunk_chars=10_000).say(_reply(f"{LONG_WORD} Yes, we are."), delay_s=WINDOW_MS / 1000 + 1.5)
    robot, mic, events, stt, question, new = _asked_then_new(espeak, late.say(_reply(joke)))
    said: list[Audio] = []

    def cut_in(event: Any) -> None:  # the person's new question starts with the reply's first audio
        if event.kind == "audio_started" and not said:
            said.append(new)
            mic.play(new)

    robot.bus.listen(cut_in)
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted and cut.reply == "" and not cut.rejoined
    kinds = _kinds(events)
    assert kinds.index("audio_started") < kinds.index("barge_in") and "turn_rejoined" not in kinds
    await _answered_alone(robot, stt, question, new)
    await robot.close()


def test_the_no_word_join_keeps_the_rejoin_window_and_zero_joins_whenever() -> None:
    assert joins_unheard(speech_end_at_ms=1000.0, onset_at_ms=2400.0, within_ms=1500)
    assert not joins_unheard(speech_end_at_ms=1000.0, onset_at_ms=3500.0, within_ms=1500)
    assert joins_unheard(speech_end_at_ms=1000.0, onset_at_ms=9000.0, within_ms=0), "0: the rule before the window"


def test_the_window_counts_from_the_last_word_and_zero_never_rejoins() -> None:
    assert rejoins(speech_end_at_ms=1000.0, onset_at_ms=2400.0, within_ms=1500)
    assert not rejoins(speech_end_at_ms=1000.0, onset_at_ms=2600.0, within_ms=1500)
    assert not rejoins(speech_end_at_ms=1000.0, onset_at_ms=1100.0, within_ms=0)


def test_waiting_words_join_the_next_as_text_or_as_one_audio() -> None:
    first, rest = Audio.silence(500), Audio.silence(300)
    waiting = Unanswered("I want to learn.", first)
    assert waiting.joined_text("how to dance") == "I want to learn. how to dance"
    assert waiting.joined_text("") == "I want to learn."
    assert waiting.joined_audio(rest).duration_ms == 800
    assert Unanswered("words").joined_audio(rest) is rest
