"""body.timed_to_speech: the gesture loops on sentence starts while the robot speaks and is cut when it stops."""

from __future__ import annotations

import asyncio
import dataclasses
from functools import partial

import pytest

from botson.body.joints import REST_ANGLES, as_dict
from botson.body.library import bundled
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.config import BodyConfig, Config, VoiceConfig
from botson.conversation import Robot
from botson.conversation.timed_gesture import SpeechTimedGesture
from botson.events import EventBus, GestureDone, GestureStarted, TurnDone
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker
from botson.voice.tts import make_tts

from .fakes import ScriptedBackend

LONG = ('{"Sentiment": "greeting", "Response": "Hello there, my friend. It is good to see you again today. '
        'I hope the trip was easy. Tell me all about it."}')
SHORT = '{"Sentiment": "dance", "Response": "Yes!"}'


@pytest.fixture(scope="module")
def espeak():
    return make_tts(VoiceConfig(tts="espeak"), load_profile("paper"))


def _robot(raw, espeak, tmp_path, time_scale, realtime, timed=True):
    bus = EventBus()
    events = []
    bus.listen(events.append)
    profile = load_profile("botson")
    body = SimBody(bus, seed=1, time_scale=time_scale)
    config = dataclasses.replace(Config(), body=BodyConfig(timed_to_speech=timed))
    robot = Robot(config, profile, Brain(profile, [ScriptedBackend([raw])]), espeak,
                  RecordingSpeaker(realtime=realtime), body, bus, out_dir=tmp_path)
    return robot, body, events


async def test_a_long_reply_replays_the_gesture_from_sentence_starts(espeak, tmp_path) -> None:
    robot, body, events = _robot(LONG, espeak, tmp_path, time_scale=0.02, realtime=True)
    await robot.start()
    await robot.reply_to_text("Hi")
    assert len(body.played()) >= 2 and set(body.played()) == {"greeting"}
    assert body.angles() == as_dict(REST_ANGLES)


async def test_a_replay_waits_for_the_next_sentence_start() -> None:
    bus = EventBus()
    body = SimBody(bus, seed=1, time_scale=0.01)
    assert await body.play("nod")
    timed = SpeechTimedGesture(body, partial(body.play, "nod"), still_s=60.0)
    timed.start()
    await body.wait_idle(5)
    await asyncio.sleep(0.2)
    assert timed.plays == 1 and not body.busy  # still, until a sentence starts
    timed.sentence_started()
    for _ in range(100):
        if timed.plays == 2:
            break
        await asyncio.sleep(0.02)
    assert timed.plays == 2 and body.played() == ["nod", "nod"]
    await timed.voice_ended()
    assert not body.busy and body.angles() == as_dict(REST_ANGLES)


async def test_a_short_reply_cuts_the_gesture_back_to_rest(espeak, tmp_path) -> None:
    robot, body, events = _robot(SHORT, espeak, tmp_path, time_scale=1.0, realtime=False)
    await robot.start()
    await robot.reply_to_text("Can you dance?")
    started = next(e for e in events if isinstance(e, GestureStarted))
    done = next(e for e in events if isinstance(e, GestureDone))
    turn_done = next(e for e in events if isinstance(e, TurnDone))
    shortest_ms = min(sum(f.ms for f in bundled()["dance"].keyframes(seed)) for seed in range(20))
    assert body.played() == ["dance"] and done.at_ms <= turn_done.at_ms
    assert done.at_ms - started.at_ms < shortest_ms / 2  # cut, not played whole
    assert body.angles() == as_dict(REST_ANGLES)


async def test_off_the_gesture_plays_once_whole_as_in_the_paper(espeak, tmp_path) -> None:
    robot, body, events = _robot(LONG, espeak, tmp_path, time_scale=0.02, realtime=True, timed=False)
    await robot.start()
    await robot.reply_to_text("Hi")
    assert body.played() == ["greeting"]
