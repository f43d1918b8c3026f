"""Taking back an end of turn when the person goes on before the robot's voice starts (turns/take_back.py).

Real ears (webrtc VAD, endpointer, eager transcriber), brain, espeak voice and sim body
on a real-time fake mic. The recogniser is a stand-in that reads the audio's length (so
a test never waits on whisper, and shows which audio was transcribed); the backend sends
the sentiment at once and holds the words back for seconds, so the voice cannot start
before the person goes on: every margin is over a second.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.config import Config, EarsConfig
from botson.conversation import Ears, Robot
from botson.conversation.turns.take_back import HELD_PAUSE_MS
from botson.ears.eager import EagerTranscriber
from botson.ears.endpoint import Endpointer, WebrtcVad
from botson.ears.sources import FakeMic
from botson.events import EventBus
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

from .turn_audio import LengthSTT, espeak_speech

END_SILENCE_MS = 400
"""Any pause this long ends the turn (the decision's rules are not under test here)."""
PAUSE_MS = 1000
FIRST = "Would you like"
WHOLE = "Would you like to hear a song?"
HALF = {"Sentiment": "happy", "Response": "I like many things."}
FULL = {"Sentiment": "dance", "Response": "Yes please, sing me one."}


class StallingBackend:
    """Sends the sentiment at once; the first half's words only after stall_s (the whole's at once)."""

    name = "stalling"
    context_tokens = 4096

    def __init__(self, stall_s: float) -> None:
        self.stall_s = stall_s
        self.requests: list[str] = []
        self.closed_early = 0

    async def stream(self, messages: list[Any], schema: Any, max_tokens: int) -> AsyncIterator[str]:
        """The reply to the last user message: its first 30 characters, then the rest."""
        text = messages[-1]["content"]
        self.requests.append(text)
        raw = json.dumps(FULL if text == WHOLE else HALF)
        done = False
        try:
            yield raw[:30]
            if text != WHOLE:
                await asyncio.sleep(self.stall_s)
            yield raw[30:]
            done = True
        finally:
            self.closed_early += not done

    def close(self) -> None:
        """Nothing to free."""


def _robot(backend: StallingBackend, espeak: Any, profile: str = "botson") -> tuple[Robot, FakeMic, list]:
    """The robot on a real-time fake mic; every event is kept."""
    bus = EventBus()
    events: list = []
    bus.listen(events.append)
    mic = FakeMic(realtime=True)
    endpointer = Endpointer(WebrtcVad(2), END_SILENCE_MS, 150, 15000, 8000, 300)
    eager = EagerTranscriber(LengthSTT(espeak_speech(FIRST).duration_ms + 700, FIRST, WHOLE)).attach(endpointer)
    brain_profile = load_profile(profile)
    robot = Robot(Config(ears=EarsConfig()), brain_profile, Brain(brain_profile, [backend]), espeak,
                  RecordingSpeaker(realtime=False), SimBody(bus, seed=1, time_scale=0.05), bus,
                  ears=Ears(mic, endpointer, eager))
    return robot, mic, events


def _kinds(events: list) -> list[str]:
    return [e.kind for e in events]


async def test_going_on_before_the_voice_starts_takes_the_end_back(espeak: Any) -> None:
    backend = StallingBackend(stall_s=4.0)
    robot, mic, events = _robot(backend, espeak)
    mic.silence(300)
    mic.play(espeak_speech(FIRST))
    mic.silence(PAUSE_MS)
    mic.play(espeak_speech("to hear a song?"))
    result = await asyncio.wait_for(robot.hear_and_reply(), 30)
    kinds = _kinds(events)
    # The end was decided in the pause, a reply to the first half started (its gesture too), and was taken back ...
    assert kinds.count("speech_ended") == 2 and kinds.count("end_taken_back") == 1
    taken = kinds.index("end_taken_back")
    assert kinds.index("speech_ended") < kinds.index("gesture_started") < taken
    assert "audio_started" not in kinds[:taken], "the person heard nothing of the first reply"
    assert "gesture_done" in kinds[taken:], "the started gesture eased back to rest"
    assert backend.closed_early == 1, "the first half's request was stopped"
    # ... then the same utterance went on: its whole audio was transcribed, the model got one sentence.
    assert result is not None and result.transcript == WHOLE and result.reply == FULL["Response"]
    assert backend.requests[-1] == WHOLE
    assert [m["content"] for m in robot.brain.history.exchanges[0]][0] == WHOLE
    assert len(robot.brain.history.exchanges) == 1
    stt = robot.ears.stt.stt  # type: ignore[union-attr]
    assert max(stt.heard_ms) > espeak_speech(FIRST).duration_ms + PAUSE_MS
    assert result.turn == 1 and result.timings_ms["speech_end_detected"] >= 0
    await robot.close()


def _cough(ms: int) -> Audio:
    """A loud unpitched burst (seeded white noise): a cough or a knock, not words."""
    noise = np.random.default_rng(3).normal(0, 6000, SPEECH_RATE_HZ * ms // 1000)
    return Audio(np.clip(noise, -32000, 32000).astype(np.int16), SPEECH_RATE_HZ)


async def test_a_noise_after_the_end_does_not_take_it_back(espeak: Any) -> None:
    backend = StallingBackend(stall_s=1.5)
    robot, mic, events = _robot(backend, espeak)
    mic.silence(300)
    mic.play(espeak_speech(FIRST))
    mic.silence(END_SILENCE_MS + 300)
    mic.play(_cough(200))
    result = await asyncio.wait_for(robot.hear_and_reply(), 30)
    assert "end_taken_back" not in _kinds(events)
    assert result is not None and result.transcript == FIRST and result.reply == HALF["Response"]
    assert backend.requests == [FIRST] and backend.closed_early == 0
    await robot.close()


async def test_the_paper_profile_never_takes_an_end_back(espeak: Any) -> None:
    robot, _mic, _events = _robot(StallingBackend(stall_s=0.0), espeak, profile="paper")
    assert robot.turn_taking.take_back is None  # type: ignore[attr-defined]
    await robot.close()


async def test_the_first_word_floor_holds_a_pause_of_up_to_a_second_not_an_unsure_wait(espeak: Any) -> None:
    robot, _mic, _events = _robot(StallingBackend(stall_s=0.0), espeak)
    take_back = robot.turn_taking.take_back  # type: ignore[attr-defined]
    voiced_at = 10_000.0  # the person's last voiced frame
    assert take_back.earliest_voice_ms(voiced_at + 200, voiced_at) == voiced_at + 400, \
        "an end at 200 ms of silence: the voice waits first_word_after_end_ms (200) more"
    assert take_back.earliest_voice_ms(voiced_at + 700, voiced_at) == voiced_at + 900
    assert take_back.earliest_voice_ms(voiced_at + 950, voiced_at) == voiced_at + HELD_PAUSE_MS > voiced_at + 1000, \
        "the floor covers pauses of up to a second"
    assert take_back.earliest_voice_ms(voiced_at + 1200, voiced_at) == voiced_at + HELD_PAUSE_MS, \
        "after the unsure 1.2 s wait the floor is already past: the voice starts when ready"
    assert take_back.earliest_voice_ms(voiced_at + 1200, None) == voiced_at + 1400, "no voiced time: the plain floor"
    await robot.close()


async def test_the_endpointer_goes_on_with_the_utterance_whose_end_was_taken_back() -> None:
    endpointer = Endpointer(WebrtcVad(2), END_SILENCE_MS, 150, 15000, 8000, 300)
    mic = FakeMic(realtime=False)
    mic.silence(300)
    mic.play(espeak_speech(FIRST))
    mic.silence(PAUSE_MS)
    mic.play(espeak_speech("to hear a song?"))
    mic.silence(1000)
    kinds: list[str] = []
    first = await endpointer.listen(mic, lambda e: kinds.append(e.kind))
    assert first is not None and kinds == ["speech_started", "speech_ended"]
    endpointer.take_back()
    whole = await endpointer.listen(mic, lambda e: kinds.append(e.kind))
    assert whole is not None and kinds[2:] == ["speech_ended"], "the same utterance: no new start"
    assert np.array_equal(whole.audio.samples[: len(first.audio.samples)], first.audio.samples)
    assert whole.audio.duration_ms > first.audio.duration_ms + PAUSE_MS
    assert whole.start_audio_ms == first.start_audio_ms
    again = Endpointer(WebrtcVad(2), END_SILENCE_MS, 150, 15000, 8000, 300)
    mic.silence(300)
    mic.play(espeak_speech(FIRST))
    mic.silence(1000)
    assert (await again.listen(mic, lambda e: None)) is not None
    fresh = await again.listen(mic, lambda e: None)
    assert fresh is None, "without take_back() the next listen starts a new utterance"


def test_eval_ears_counts_the_splits_a_take_back_cannot_catch() -> None:
    from botson.ears.end_of_turn import TurnPolicy
    from botson.ears.evaluate_turns import NEVER_MS, TAKE_BACK_WINDOW_MS, Observed, Pause, score
    from botson.ears.testset import Item

    def paused(length_ms: float) -> Observed:
        item = Item("pause-x", "espeak", "I like pizza. And you?", [(0.0, 500.0), (1500.0, 2000.0)], 4000.0, {})
        return Observed(item, "clean", [Pause(length_ms, False, 0.9, "I like pizza.", 0.0, 0.0),
                                        Pause(NEVER_MS, True, 0.9, "I like pizza. And you?", 0.0, 0.0)])

    # "I like pizza." ends at 200 ms of silence: going on 300 ms later is caught, 600 ms later is not.
    result = score(TurnPolicy(), [paused(200 + TAKE_BACK_WINDOW_MS - 100), paused(200 + TAKE_BACK_WINDOW_MS + 200)])
    assert result["split_paused"] == 2 and result["split_after_take_back"] == 1


async def test_the_thinking_glance_turns_back_when_the_end_is_taken_back() -> None:
    from botson.conversation.glance import NECK_REST_DEG, Glance
    from botson.events import EndTakenBack, SpeechEnded, ThinkingGlance

    events: list = []
    bus = EventBus()
    bus.listen(events.append)
    body = SimBody(bus, seed=1, time_scale=0.05)
    glance = Glance(body, bus, 12.0)
    bus.emit(SpeechEnded(turn=1))
    await glance.settle()
    bus.emit(EndTakenBack(turn=1))  # the person goes on: the robot looks back at them and listens
    await glance.settle()
    assert [e.reason for e in events if isinstance(e, ThinkingGlance)] == ["thinking", "back"]
    assert body.angles()["neck"] == NECK_REST_DEG and not glance.aside
