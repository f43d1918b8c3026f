"""The turn loop with real voice and simulated body, and a scripted stand-in for the cloud model."""


from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.config import Config
from botson.conversation import Robot
from botson.events import EventBus
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

from .fakes import ScriptedBackend


def _robot(backends, espeak, tmp_path, gesture_mode="sentiment", body=None):
    bus = EventBus()
    events = []
    bus.listen(events.append)
    profile = load_profile("botson")
    robot = Robot(Config(), profile, Brain(profile, backends), espeak, RecordingSpeaker(realtime=False),
                  body or SimBody(bus, seed=1, time_scale=0.05), bus, gesture_mode=gesture_mode,
                  out_dir=tmp_path)
    return robot, events


def _first(events, kind):
    return next(e for e in events if e.kind == kind)


async def test_a_turn_speaks_gestures_and_times_itself(espeak, tmp_path):
    model = ScriptedBackend(['{"Sentiment": "greeting", "Response": "Hello there, friend! I am Botson. '
                             'How can I help you today?"}'])
    robot, events = _robot([model], espeak, tmp_path)
    await robot.start()
    result = await robot.reply_to_text("Hi Botson")
    assert result.sentiment == "greeting" and result.gesture == "greeting"
    assert result.reply.startswith("Hello there, friend!")
    assert {"first_token", "sentiment_known", "first_audio", "turn_done"} <= set(result.timings_ms)
    # Sentiment first: the gesture starts before the voice does.
    assert _first(events, "gesture_started").at_ms <= _first(events, "audio_started").at_ms
    assert sum(e.kind == "audio_started" for e in events) >= 2  # spoken sentence by sentence
    assert result.audio_path.endswith(".wav") and (tmp_path / result.audio_path.split("/")[-1]).stat().st_size > 10000
    assert events[-1].kind == "turn_done"


async def test_history_carries_into_the_next_turn_and_resets_on_a_new_conversation(espeak, tmp_path):
    model = ScriptedBackend(['{"Sentiment": "happy", "Response": "Nice to meet you, Sam."}'] * 3)
    robot, _ = _robot([model], espeak, tmp_path)
    await robot.reply_to_text("My name is Sam.")
    await robot.reply_to_text("What do you think of that?")
    first, second = model.requests[0], model.requests[1]
    assert second[0]["role"] == "system"  # the pre-prompt (and any examples) come first
    assert len(second) == len(first) + 3  # the exchange, and memory's note (a model that answers ask-backs itself)
    assert second[-2] == {"role": "system", "content": "You are talking with Sam."}
    assert [(m["role"], m["content"]) for m in second[-4:-2]] == [
        ("user", "My name is Sam."), ("assistant", second[-3]["content"])]
    assert "Nice to meet you, Sam." in second[-3]["content"]
    assert second[-1] == {"role": "user", "content": "What do you think of that?"}
    await robot.new_conversation()
    await robot.reply_to_text("Hello")
    assert len(model.requests[2]) == len(first)


async def test_garbage_from_the_model_still_yields_a_spoken_gestured_reply(espeak, tmp_path):
    model = ScriptedBackend(["<<<}}} not json at all"])
    robot, events = _robot([model], espeak, tmp_path)
    result = await robot.reply_to_text("Hello?")
    assert result.reply and result.sentiment in load_profile("botson").sentiment_names
    assert result.repaired
    assert any(e.kind == "audio_started" for e in events)
    assert any(e.kind == "gesture_started" for e in events)


async def test_failing_model_falls_back_then_apologises(espeak, tmp_path):
    broken = ScriptedBackend(fail="connection refused")
    spare = ScriptedBackend(['{"Sentiment": "serious", "Response": "Let me think about that."}'])
    robot, events = _robot([broken, spare], espeak, tmp_path)
    result = await robot.reply_to_text("What is two plus two?")
    assert result.reply == "Let me think about that."
    assert any(e.kind == "error" and "connection refused" in e.message for e in events)
    robot_alone, _ = _robot([ScriptedBackend(fail="down")], espeak, tmp_path)
    apology = await robot_alone.reply_to_text("Hello?")
    assert "sorry" in apology.reply.lower() and apology.sentiment == "serious"


class UnpluggedBody(SimBody):
    """A body whose board vanished: every command raises."""

    async def play(self, gesture, seed=None, turn=0):
        raise OSError("device disconnected")


async def test_an_unplugged_body_does_not_end_the_conversation(espeak, tmp_path):
    model = ScriptedBackend(['{"Sentiment": "dance", "Response": "Let us dance!"}'])
    bus_robot, events = _robot([model], espeak, tmp_path)
    robot = Robot(bus_robot.config, bus_robot.profile, bus_robot.brain, espeak, RecordingSpeaker(realtime=False),
                  UnpluggedBody(bus_robot.bus), bus_robot.bus)
    result = await robot.reply_to_text("Dance with me")
    assert result.reply == "Let us dance!"
    assert any(e.kind == "error" and e.stage == "body" for e in events)


async def test_gesture_modes_off_and_random(espeak, tmp_path):
    reply = '{"Sentiment": "sad", "Response": "I am sorry to hear that."}'
    off, off_events = _robot([ScriptedBackend([reply])], espeak, tmp_path, gesture_mode="off")
    result = await off.reply_to_text("My cat is ill.")
    assert result.gesture == "" and not any(e.kind == "gesture_started" for e in off_events)
    rnd, _ = _robot([ScriptedBackend([reply] * 12)], espeak, tmp_path, gesture_mode="random")
    gestures = {(await rnd.reply_to_text("again")).gesture for _ in range(12)}
    assert len(gestures) >= 2 and gestures <= set(load_profile("botson").sentiment_names)


async def test_concurrent_typed_messages_take_turns(espeak, tmp_path):
    import asyncio

    model = ScriptedBackend(['{"Sentiment": "happy", "Response": "One."}',
                             '{"Sentiment": "sad", "Response": "Two."}'])
    robot, events = _robot([model], espeak, tmp_path)
    first, second = await asyncio.gather(robot.reply_to_text("a"), robot.reply_to_text("b"))
    assert (first.turn, second.turn) == (1, 2)
    done = [e.turn for e in events if e.kind == "turn_done"]
    starts = [e.turn for e in events if e.kind == "transcript"]
    assert starts == [1, 2] and done == [1, 2]
    # the second turn began only after the first was done
    first_done = next(e.at_ms for e in events if e.kind == "turn_done" and e.turn == 1)
    assert next(e.at_ms for e in events if e.kind == "transcript" and e.turn == 2) >= first_done
