"""Profiles whose model chooses (expressive) or composes (compose) the gesture, in the same single inference."""

from __future__ import annotations

import json

import pytest

from botson.body.sim import SimBody
from botson.brain.brain import Brain, reply_schema
from botson.brain.gesture_field import read_gesture
from botson.config import Config
from botson.conversation import Robot
from botson.events import EventBus, SentimentKnown
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

from .fakes import ScriptedBackend

NOD_REPLY = '{"Sentiment": "serious", "Gesture": "nod", "Response": "Yes, that is right. Water boils at 100 degrees."}'


def _robot(profile_name, raw, espeak, tmp_path):
    bus = EventBus()
    events = []
    bus.listen(events.append)
    profile = load_profile(profile_name)
    body = SimBody(bus, seed=1, time_scale=0.05)
    robot = Robot(Config(), profile, Brain(profile, [ScriptedBackend([raw])]), espeak,
                  RecordingSpeaker(realtime=False), body, bus, out_dir=tmp_path)
    return robot, body, events


def test_the_schemas_put_the_gesture_between_sentiment_and_response_and_the_paper_s_stays() -> None:
    assert list(reply_schema(load_profile("paper"))["properties"]) == ["Sentiment", "Response"]
    expressive = reply_schema(load_profile("expressive"))
    assert list(expressive["properties"]) == ["Sentiment", "Gesture", "Response"] == expressive["required"]
    assert {"nod", "shrug", "greeting"} <= set(expressive["properties"]["Gesture"]["enum"])
    assert reply_schema(load_profile("compose"))["properties"]["Gesture"]["type"] == "array"
    assert [s.letter for s in load_profile("expressive").sentiments] == list("abcde")


def test_the_gesture_is_read_as_soon_as_its_value_closes() -> None:
    assert read_gesture('{"Sentiment": "happy", "Gesture": "no') is None
    assert read_gesture('{"Sentiment": "happy", "Gesture": "nod", "Resp') == "nod"
    assert read_gesture('{"Gesture": [{"ms": 300, "neck": 100}') is None
    assert json.loads(read_gesture('{"Gesture": [{"ms": 300, "neck": 100}], "R') or "") == [{"ms": 300, "neck": 100}]


async def test_expressive_plays_the_gesture_the_model_chose(espeak, tmp_path) -> None:
    robot, body, events = _robot("expressive", NOD_REPLY, espeak, tmp_path)
    await robot.start()
    result = await robot.reply_to_text("Does water boil at 100 degrees?")
    assert result.sentiment == "serious" and result.gesture == "nod" and body.played() == ["nod"]
    known = next(e for e in events if isinstance(e, SentimentKnown))
    assert known.gesture == "nod" and result.reply.startswith("Yes, that is right.")


async def test_compose_streams_the_model_s_keyframes_checked(espeak, tmp_path) -> None:
    frames = [{"ms": 100, "right_arm": 175, "neck": 140}, {"ms": 300, "right_arm": 120}]
    raw = json.dumps({"Sentiment": "happy", "Gesture": frames, "Response": "Look at me go!"})
    robot, body, events = _robot("compose", raw, espeak, tmp_path)
    await robot.start()
    result = await robot.reply_to_text("Show me a move")
    assert result.gesture == "composed" and body.played() == ["composed"]
    assert max(p["neck"] for p in body.poses()) == 135 and max(p["right_arm"] for p in body.poses()) == 175


@pytest.mark.parametrize("gesture", ['"moonwalk"', '[{"ms": 86400000, "neck": 100}]', '[{"ms": 100, "tail": 3}]',
                                     '"I would wave my arms"', "[]"])
async def test_a_refused_gesture_is_replaced_by_the_sentiment_s_and_the_reply_is_spoken(espeak, tmp_path,
                                                                                          gesture) -> None:
    raw = '{"Sentiment": "sad", "Gesture": ' + gesture + ', "Response": "I am sorry to hear that."}'
    robot, body, events = _robot("compose", raw, espeak, tmp_path)
    await robot.start()
    result = await robot.reply_to_text("My cat is ill")
    assert result.gesture == "sad" and body.played() == ["sad"] and result.reply == "I am sorry to hear that."
    errors = [e.message for e in events if e.kind == "error"]
    assert len(errors) == 1 and errors[0].startswith("gesture refused (") and errors[0].endswith("playing sad")
