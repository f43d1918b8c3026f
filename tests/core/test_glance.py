"""The thinking glance: the neck turns aside while Botson waits through a pause or thinks, and back to answer."""

from __future__ import annotations

import pytest

from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.scripted import ScriptedBackend
from botson.config import Config, EarsConfig, load_config
from botson.conversation import Ears, Robot
from botson.conversation.glance import NECK_REST_DEG, Glance, make_glance
from botson.ears import make_hearing
from botson.ears.sources import FakeMic
from botson.ears.turnset import espeak_ssml
from botson.errors import ConfigError
from botson.events import (
    AudioStarted,
    Event,
    EventBus,
    PauseHeld,
    SpeechEnded,
    SpeechResumed,
    ThinkingGlance,
)
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker
from botson.voice.tts import EspeakTTS

ASIDE_DEG = 12.0
REPLY = '{"Sentiment": "happy", "Response": "The beach sounds lovely. Take a hat!"}'


def _sim(events: list[Event]) -> tuple[EventBus, SimBody]:
    bus = EventBus()
    bus.listen(events.append)
    return bus, SimBody(bus, seed=1, time_scale=0.05)


def _glances(events: list[Event]) -> list[str]:
    return [e.reason for e in events if isinstance(e, ThinkingGlance)]


async def test_aside_at_a_held_pause_back_when_the_person_goes_on_aside_again_at_the_end() -> None:
    events: list[Event] = []
    bus, body = _sim(events)
    glance = Glance(body, bus, ASIDE_DEG)
    bus.emit(PauseHeld(turn=1, silence_ms=400, wait_ms=2000))
    await glance.settle()
    assert body.angles()["neck"] == NECK_REST_DEG + ASIDE_DEG and glance.aside
    bus.emit(SpeechResumed(turn=1))
    await glance.settle()
    assert body.angles()["neck"] == NECK_REST_DEG and not glance.aside
    bus.emit(SpeechEnded(turn=1))
    await glance.settle()
    bus.emit(AudioStarted(turn=1, text="Hi."))  # no gesture: the voice brings the head back
    await glance.settle()
    assert _glances(events) == ["pause", "back", "thinking", "back"] and body.angles()["neck"] == NECK_REST_DEG


async def test_a_gesture_owns_the_neck() -> None:
    events: list[Event] = []
    bus, body = _sim(events)
    glance = Glance(body, bus, -ASIDE_DEG)
    bus.emit(SpeechEnded(turn=1))
    await glance.settle()
    assert await body.play("happy", turn=1)  # takes the neck over, ends at rest
    bus.emit(AudioStarted(turn=1, text="Yes!"))
    bus.emit(PauseHeld(turn=2, silence_ms=400, wait_ms=2000))  # refused while the gesture plays
    await glance.settle()
    assert _glances(events) == ["thinking"] and not glance.aside
    assert await body.wait_idle(10.0) and body.angles()["neck"] == NECK_REST_DEG


def test_only_profiles_that_ask_glance_and_never_over_head_tracking() -> None:
    bus = EventBus()
    body = SimBody(bus)

    def robot(profile: str, **eyes: object) -> Robot:
        config = load_config(overrides={f"eyes.{key}": value for key, value in eyes.items()})
        made = load_profile(profile)
        return Robot(config, made, Brain(made, []), EspeakTTS(), RecordingSpeaker(realtime=False), body, bus)

    assert load_profile("botson").thinking_glance_deg and not load_profile("paper").thinking_glance_deg
    assert isinstance(make_glance(robot("botson")), Glance)
    assert make_glance(robot("paper")) is None
    assert make_glance(robot("botson", camera="video:x.mp4", track=True)) is None


def test_a_glance_past_the_neck_limits_is_refused(tmp_path) -> None:  # type: ignore[no-untyped-def]
    text = tmp_path / "p.toml"
    text.write_text('name = "x"\npreprompt = "Hi"\nfallback_sentiment = "happy"\nthinking_glance_deg = 60\n'
                    '[[sentiments]]\nletter = "a"\nname = "happy"\ngesture = "happy"\n')
    with pytest.raises(ConfigError, match=r"thinking_glance_deg = 60(\.0)?: allowed values are -45 to 45"):
        load_profile(str(text))


@pytest.fixture(scope="module")
def whisper():  # type: ignore[no-untyped-def]
    from botson.ears.stt import make_stt

    return make_stt(EarsConfig())


async def test_a_spoken_turn_glances_through_the_pause_and_before_it_answers(whisper) -> None:  # type: ignore[no-untyped-def]
    events: list[Event] = []
    bus, body = _sim(events)
    mic = FakeMic()
    mic.silence(400)
    mic.play(espeak_ssml('I was thinking about <break time="900ms"/> going to the beach tomorrow.', "en-us", 165, 50))
    mic.silence(3000)
    hearing = make_hearing(EarsConfig(), 800, source=mic, stt=whisper, short_end_silence_ms=200)
    assert hearing.endpointer.end_of_turn is not None
    hearing.endpointer.end_of_turn.wait = True  # faster than real time: as if the model and whisper were instant
    hearing.stt.wait_for_text = True  # type: ignore[attr-defined]
    profile = load_profile("botson")
    robot = Robot(Config(), profile, Brain(profile, [ScriptedBackend([REPLY])]), EspeakTTS(),
                  RecordingSpeaker(realtime=False), body, bus, ears=Ears(mic, hearing.endpointer, hearing.stt))
    robot.glance = make_glance(robot)
    result = await robot.hear_and_reply()
    await robot.glance.settle()
    assert result is not None and "beach" in result.transcript
    kinds = [e.kind for e in events if e.kind in ("pause_held", "speech_resumed", "speech_ended", "thinking_glance",
                                                   "gesture_started", "audio_started")]
    assert kinds[:3] == ["pause_held", "thinking_glance", "speech_resumed"]  # waited through the pause, looking away
    ended = kinds.index("speech_ended")
    assert "thinking_glance" in kinds[ended:kinds.index("gesture_started")]  # then a glance before the gesture
    assert kinds.index("gesture_started") < kinds.index("audio_started")  # ... and the body before the voice
    await robot.close()
