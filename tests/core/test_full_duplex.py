"""Full duplex: the robot keeps listening while it speaks; talking over it cuts the reply, a cough does not.

A real-time fake mic that hears no echo (a mic behind a perfect echo canceller)
carries the person's speech; the robot speaks with espeak-ng through a paced
recording speaker, so the person's words really arrive while the reply plays.
"""

from __future__ import annotations

import asyncio
import json
from typing import Any

import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.history import CUT_NOTE, cut_marked
from botson.brain.scripted import ScriptedBackend
from botson.config import Config, EarsConfig
from botson.conversation import Ears, Robot
from botson.conversation.turns.choose import turn_taking_for
from botson.conversation.turns.full_duplex import FullDuplex
from botson.conversation.turns.half_duplex import HalfDuplex
from botson.ears.endpoint import Endpointer, make_vad
from botson.ears.sources import FakeMic
from botson.events import EventBus
from botson.profile import load_profile
from botson.trigger.triggers import HandsFreeTrigger
from botson.voice.speakers import RecordingSpeaker

from .turn_audio import espeak_speech

END_SILENCE_MS = 600
LONG_REPLY = ("Rome was founded long ago on seven hills beside a river. It grew from a small town into a great "
              "empire. Its roads ran from Britain to Egypt. Its laws are still read by students today. "
              "Would you like to hear about its emperors?")


class CountingSTT:
    """A recogniser that names each utterance by its length, and keeps the lengths it heard."""

    name = "length"

    def __init__(self) -> None:
        self.heard_ms: list[float] = []

    def transcribe(self, audio: Audio) -> str:
        """'utterance N' for the Nth utterance heard."""
        self.heard_ms.append(audio.duration_ms)
        return f"utterance {len(self.heard_ms)}"


def _robot(espeak: Any, backend: ScriptedBackend, config: Config | None = None,
           echo_free: bool = True) -> tuple[Robot, FakeMic, list, CountingSTT]:
    """A full-duplex robot: real VAD and endpointer on a real-time echo-free fake mic, a paced speaker."""
    bus = EventBus()
    events: list = []
    bus.listen(events.append)
    mic = FakeMic(realtime=True, echo_free=echo_free)
    stt = CountingSTT()
    config = config or Config(ears=EarsConfig(speculative_reply=False, duplex="auto"))
    endpointer = Endpointer(make_vad(config.ears), END_SILENCE_MS, 150, 15000, 8000, 300)
    profile = load_profile("botson")
    ears = Ears(mic, endpointer, stt)
    robot = Robot(config, profile, Brain(profile, [backend]), espeak, RecordingSpeaker(realtime=True),
                  SimBody(bus, seed=1, time_scale=0.05), bus, ears=ears,
                  turn_taking=turn_taking_for(config, profile, mic))
    return robot, mic, events, stt


def _kinds(events: list) -> list[str]:
    return [e.kind for e in events]


async def test_talking_over_the_reply_cuts_it_and_the_new_utterance_is_heard_whole(espeak: Any) -> None:
    first, second = espeak_speech("Tell me about Rome."), espeak_speech("Wait, what about Greece instead?")
    backend = ScriptedBackend().say(json.dumps({"Sentiment": "happy", "Response": LONG_REPLY}))
    backend.say(json.dumps({"Sentiment": "happy", "Response": "Greece it is."}))
    robot, mic, events, stt = _robot(espeak, backend)
    assert isinstance(robot.turn_taking, FullDuplex)
    mic.silence(300)
    mic.play(first)
    mic.silence(END_SILENCE_MS + 4000)  # the reply (about 12 s of speech) is well under way by then
    mic.play(second)
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted
    # What the person heard is a proper beginning of the reply, and that is all the record and history keep.
    assert cut.reply and LONG_REPLY.startswith(cut.reply.rstrip(".?!")[:20])
    assert len(cut.reply.split()) < len(LONG_REPLY.split())
    assert _kinds(events).index("voice_paused") < _kinds(events).index("reply_interrupted")
    interrupted = next(e for e in events if e.kind == "reply_interrupted")
    assert interrupted.spoken == cut.reply and interrupted.reaction_ms > 0
    said = json.loads(robot.brain.history.exchanges[0][1]["content"])
    assert said["Response"] == cut.reply
    assert next(e for e in events if e.kind == "audio_ended" and e.stopped)
    # The voice stopped with a fade, not a click: the last stopped playback ends in silence.
    stopped = robot.speaker.played()[-1].samples  # type: ignore[attr-defined]
    assert abs(int(stopped[-1])) < 200
    assert await robot.body.wait_idle(5.0), "the body eased to rest"
    # The barge-in's own audio was not lost: the next turn hears the second utterance from its start.
    answer = await robot.hear_and_reply()
    assert answer is not None and not answer.interrupted and answer.reply == "Greece it is."
    assert stt.heard_ms[-1] >= second.duration_ms - 60
    assert [u["content"] for u, _ in robot.brain.history.exchanges] == ["utterance 1", "utterance 2"]
    shown = backend.requests[1][-2]["content"]  # the next request: a capable model saw where it was cut
    assert shown == f"happy|{cut_marked(cut.reply)}" and shown.endswith(CUT_NOTE)
    await robot.close()


async def test_a_cough_or_a_short_noise_does_not_stop_the_robot(espeak: Any) -> None:
    first = espeak_speech("Tell me about Rome.")
    hum = Audio(espeak_speech("Hmm, right.").samples[: SPEECH_RATE_HZ * 180 // 1000], SPEECH_RATE_HZ)
    reply = "Rome was founded on seven hills. It grew into a great empire over many centuries."
    backend = ScriptedBackend().say(json.dumps({"Sentiment": "happy", "Response": reply}))
    robot, mic, events, _stt = _robot(espeak, backend)
    mic.silence(300)
    mic.play(first)
    mic.silence(END_SILENCE_MS + 2000)
    mic.play(hum)  # 180 ms of voice: the robot falters, then goes on
    result = await robot.hear_and_reply()
    assert result is not None and not result.interrupted
    assert result.reply == reply
    assert "reply_interrupted" not in _kinds(events)
    if "voice_paused" in _kinds(events):
        assert "voice_resumed" in _kinds(events)
    await robot.close()


async def test_a_mic_that_ends_over_a_paused_voice_lets_the_reply_go_on(espeak: Any) -> None:
    """The voice paused for a burst, then the barge-in watch lost its mic: the reply resumes and ends (it hung)."""
    first = espeak_speech("Tell me about Rome.")
    hum = Audio(espeak_speech("Hmm, right.").samples[: SPEECH_RATE_HZ * 180 // 1000], SPEECH_RATE_HZ)
    reply = "Rome was founded on seven hills. It grew into a great empire over many centuries."
    backend = ScriptedBackend().say(json.dumps({"Sentiment": "happy", "Response": reply}))
    robot, mic, events, _stt = _robot(espeak, backend)
    robot.bus.listen(lambda event: mic.close() if event.kind == "voice_paused" else None)
    mic.silence(300)
    mic.play(first)
    mic.silence(END_SILENCE_MS + 2000)
    mic.play(hum)
    result = await asyncio.wait_for(robot.hear_and_reply(), 60)  # a guard against the hang, not a timing
    assert "voice_paused" in _kinds(events) and "voice_resumed" in _kinds(events)
    assert result is not None and not result.interrupted and result.reply == reply
    await robot.close()


@pytest.mark.parametrize("join", ["audio", "text"])
async def test_words_said_while_the_robot_is_still_thinking_are_answered_together(espeak: Any, join: str) -> None:
    first, more = espeak_speech("Tell me about Rome."), espeak_speech("and its emperors please.")
    backend = ScriptedBackend().say(json.dumps({"Sentiment": "happy", "Response": "Too late."}), delay_s=0.5)
    backend.say(json.dumps({"Sentiment": "happy", "Response": "Augustus was the first."}))
    config = Config(ears=EarsConfig(speculative_reply=False, duplex="auto", rejoin_words=join))  # type: ignore[arg-type]
    robot, mic, events, stt = _robot(espeak, backend, config)
    mic.silence(300)
    mic.play(first)
    mic.silence(END_SILENCE_MS + 300)
    mic.play(more)  # goes on while the slow model is still composing its first words
    cut = await robot.hear_and_reply()
    assert cut is not None and cut.interrupted and cut.reply == ""
    answer = await robot.hear_and_reply()
    # 'audio': the first words' audio and the rest's are transcribed as one; 'text': the transcripts are joined
    joined = "utterance 2" if join == "audio" else "utterance 1 utterance 2"
    assert answer is not None and answer.transcript == joined
    if join == "audio":
        assert stt.heard_ms[-1] >= first.duration_ms + more.duration_ms
    assert answer.reply == "Augustus was the first."
    assert [u["content"] for u, _ in robot.brain.history.exchanges] == [joined]
    await robot.close()


def test_full_duplex_only_where_the_mic_cannot_hear_the_robot(capsys: pytest.CaptureFixture[str]) -> None:
    botson, paper = load_profile("botson"), load_profile("paper")
    echo_free, plain = FakeMic(echo_free=True), FakeMic()
    auto, full, half = (Config(ears=EarsConfig(duplex=d)) for d in ("auto", "full", "half"))  # type: ignore[arg-type]
    assert turn_taking_for(auto, botson, echo_free) is FullDuplex
    assert turn_taking_for(auto, paper, echo_free) is HalfDuplex, "the paper profile keeps its half-duplex turn"
    assert turn_taking_for(auto, botson, plain) is HalfDuplex
    assert turn_taking_for(half, botson, echo_free) is HalfDuplex
    assert turn_taking_for(Config(), botson, echo_free) is HalfDuplex, "full duplex is opt-in"
    assert turn_taking_for(full, botson, plain) is HalfDuplex
    assert "half duplex" in capsys.readouterr().err
    assert turn_taking_for(full, paper, echo_free) is FullDuplex


class Tally:
    """Counts events of one kind on a bus; reached(n) waits until n of them were seen."""

    def __init__(self, bus: EventBus, kind: str) -> None:
        self.kind, self.count, self._changed = kind, 0, asyncio.Event()
        bus.listen(self._see)

    def _see(self, event: Any) -> None:
        if event.kind == self.kind:
            self.count += 1
            self._changed.set()

    async def reached(self, n: int) -> None:
        while self.count < n:
            self._changed.clear()
            await self._changed.wait()


async def test_hands_free_starts_at_the_first_words_and_ends_quietly(espeak: Any) -> None:
    backend = ScriptedBackend()
    for _ in range(2):
        backend.say(json.dumps({"Sentiment": "greeting", "Response": "Hello there."}))
    robot, mic, events, _stt = _robot(espeak, backend)
    started, done = Tally(robot.bus, "conversation_started"), Tally(robot.bus, "turn_done")
    trigger = HandsFreeTrigger(quiet_s=1.0)
    mic.silence(1500)  # nobody yet: nothing is said
    mic.play(espeak_speech("Hello robot."))
    run = asyncio.create_task(robot.run(trigger))
    try:
        async with asyncio.timeout(60):
            await done.reached(1)
            await started.reached(2)  # a second of quiet ended the first conversation
            mic.play(espeak_speech("Hello again."))
            await done.reached(2)
    finally:
        trigger.close()
        run.cancel()
        await asyncio.gather(run, return_exceptions=True)
    spoken = [e.text for e in events if e.kind == "audio_started"]
    assert spoken == ["Hello there.", "Hello there."], "no 'press the button' line when nobody spoke"
    turns = [(e.turn, e.kind) for e in events if e.kind in ("conversation_started", "turn_done")]
    assert turns[:4] == [(0, "conversation_started"), (1, "turn_done"), (0, "conversation_started"),
                         (1, "turn_done")]
    await robot.close()
