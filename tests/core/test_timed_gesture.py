"""body.timed_to_speech: the gesture starts with each sentence's words, lasts its audio, and is cut when the voice stops."""

from __future__ import annotations

import asyncio
import dataclasses

from botson.body.joints import REST_ANGLES, as_dict
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.config import BodyConfig, Config
from botson.conversation import Robot
from botson.conversation.timed_gesture import MIN_PLAY_MS, SpeechTimedGesture
from botson.events import AudioEnded, AudioStarted, EventBus, GestureDone, GestureStarted, TurnDone
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

from .fakes import ScriptedBackend

LONG = '{"Sentiment": "greeting", "Response": "Hello there, my friend. It is good to see you again today."}'
SHORT = '{"Sentiment": "dance", "Response": "Yes!"}'


def _robot(raw, espeak, tmp_path, timed=True, time_scale=1.0):
    bus = EventBus()
    events = []
    bus.listen(events.append)
    profile = load_profile("botson")
    body = SimBody(bus, seed=1, time_scale=time_scale)
    config = dataclasses.replace(Config(), body=BodyConfig(timed_to_speech=timed, seed=1))
    robot = Robot(config, profile, Brain(profile, [ScriptedBackend([raw])]), espeak,
                  RecordingSpeaker(realtime=True), body, bus, out_dir=tmp_path)
    return robot, body, events


async def test_a_long_reply_plays_the_gesture_with_each_sentence_s_words_and_ends_with_them(espeak, tmp_path) -> None:
    robot, body, events = _robot(LONG, espeak, tmp_path)
    await robot.start()
    await robot.reply_to_text("Hi")
    kinds = [type(e).__name__ for e in events if isinstance(e, AudioStarted | AudioEnded | GestureStarted)]
    assert kinds.index("AudioStarted") < kinds.index("GestureStarted")  # the words start it
    sentences = [e for e in events if isinstance(e, AudioStarted)]
    assert len(sentences) == 2 and all(e.audio_ms > 0 for e in sentences)
    assert len(body.played()) >= 2 and set(body.played()) == {"greeting"}
    last_audio = max(e.at_ms for e in events if isinstance(e, AudioEnded))
    last_done = max(e.at_ms for e in events if isinstance(e, GestureDone))
    turn_done = next(e for e in events if isinstance(e, TurnDone))
    assert last_done <= turn_done.at_ms and body.angles() == as_dict(REST_ANGLES)
    assert last_done - last_audio < 2000  # not the whole greeting played after the last word (generous)


class _Recorder:
    """A play_fitted that records the lengths asked for, on a sim body."""

    def __init__(self, body: SimBody) -> None:
        self.body, self.targets_ms = body, []

    async def __call__(self, target_ms: float) -> bool:
        self.targets_ms.append(target_ms)
        return await self.body.play("nod")


async def _plays(timed: SpeechTimedGesture, count: int) -> None:
    for _ in range(1000):
        if timed.plays == count:
            return
        await asyncio.sleep(0.01)


async def test_each_sentence_start_asks_for_a_play_as_long_as_its_audio() -> None:
    body = SimBody(EventBus(), seed=1, time_scale=0.01)
    recorder = _Recorder(body)
    timed = SpeechTimedGesture(body, recorder)
    timed.sentence_started(300.0)  # a one-word reply: the shortest play (cut at the voice's end)
    await _plays(timed, 1)
    assert recorder.targets_ms == [MIN_PLAY_MS]
    await body.wait_idle(10)
    timed.sentence_started(2500.0)
    await _plays(timed, 2)
    assert timed.plays == 2 and 500 <= recorder.targets_ms[1] <= 2500  # what is left of the sentence (generous)
    assert body.played() == ["nod", "nod"]
    await timed.voice_ended()
    assert not body.busy and body.angles() == as_dict(REST_ANGLES)


async def test_a_short_reply_cuts_the_gesture_back_to_rest(espeak, tmp_path) -> None:
    robot, body, events = _robot(SHORT, espeak, tmp_path)
    await robot.start()
    await robot.reply_to_text("Can you dance?")
    started = next(e for e in events if isinstance(e, GestureStarted))
    done = next(e for e in events if isinstance(e, GestureDone))
    turn_done = next(e for e in events if isinstance(e, TurnDone))
    assert body.played() == ["dance"] and started.at_ms < done.at_ms <= turn_done.at_ms
    assert body.angles() == as_dict(REST_ANGLES)


async def test_off_the_gesture_plays_once_whole_as_in_the_paper(espeak, tmp_path) -> None:
    robot, body, events = _robot(SHORT, espeak, tmp_path, timed=False, time_scale=0.05)
    await robot.start()
    await robot.reply_to_text("Hi")
    started = next(e for e in events if isinstance(e, GestureStarted))
    first_audio = next(e for e in events if isinstance(e, AudioStarted))
    assert body.played() == ["dance"] and started.at_ms < first_audio.at_ms  # with the sentiment, before the words
