"""Presence with hands-free listening: a face for about a second starts a conversation (a wave, no button), the robot
listens silently while the person is quiet, answers when they speak, and the conversation ends once they have left."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any

import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.scripted import ScriptedBackend
from botson.config import Config, EarsConfig, EyesConfig, VoiceConfig
from botson.conversation import Ears, Robot
from botson.conversation.turns.choose import turn_taking_for
from botson.ears.endpoint import Endpointer, make_vad
from botson.ears.sources import FakeMic
from botson.events import Event, EventBus
from botson.eyes.detectors import FaceDetector
from botson.eyes.eyes import Eyes
from botson.profile import load_profile
from botson.trigger.presence import PresenceTrigger, attach_presence
from botson.voice.speakers import RecordingSpeaker
from botson.voice.tts import EspeakTTS, make_tts

from .fake_camera import FakeCamera
from .test_eyes import KeepOpen


class NamedSTT:
    """A recogniser that names each utterance by its order."""

    name = "named"

    def __init__(self) -> None:
        self.heard = 0

    def transcribe(self, audio: Audio) -> str:
        self.heard += 1
        return f"utterance {self.heard}"


class Seen:
    """The bus's events, and a wait until one of a kind has come n times."""

    def __init__(self, bus: EventBus) -> None:
        self.events: list[Event] = []
        self._changed = asyncio.Event()
        bus.listen(self._see)

    def _see(self, event: Event) -> None:
        self.events.append(event)
        self._changed.set()

    def count(self, kind: str) -> int:
        return sum(e.kind == kind for e in self.events)

    async def reached(self, kind: str, n: int) -> None:
        while self.count(kind) < n:
            self._changed.clear()
            await self._changed.wait()


@pytest.fixture(scope="module")
def espeak() -> Any:
    return make_tts(VoiceConfig(tts="espeak"), load_profile("paper"))


async def test_a_face_starts_a_hands_free_conversation_that_lasts_while_the_person_is_there(
        face_video: Path, detector: FaceDetector, espeak: Any) -> None:
    bus = EventBus()
    seen = Seen(bus)
    mic = FakeMic(realtime=True, echo_free=True)
    config = Config(ears=EarsConfig(speculative_reply=False, duplex="half"))
    profile = load_profile("botson")
    body = SimBody(bus, seed=1, time_scale=0.05)
    backend = ScriptedBackend().say(json.dumps({"Sentiment": "happy", "Response": "Hello there."}))
    robot = Robot(config, profile, Brain(profile, [backend]), espeak, RecordingSpeaker(realtime=True), body, bus,
                  ears=Ears(mic, Endpointer(make_vad(config.ears), 600, 150, 15000, 8000, 300), NamedSTT()),
                  turn_taking=turn_taking_for(config, profile, mic))
    camera = FakeCamera(face_video)
    robot.eyes = Eyes(EyesConfig(camera="camera:9", fps=30.0), bus, body, open_source=camera.open,
                      detector=KeepOpen(detector))
    trigger = PresenceTrigger(presence_ms=1000, absent_ms=2000)
    trigger.listen_ms = 400
    attach_presence(trigger, robot)
    await robot.start()
    run = asyncio.create_task(robot.run(trigger))
    try:
        async with asyncio.timeout(60):
            await seen.reached("conversation_started", 1)
            await seen.reached("no_speech", 2)  # the person is there but quiet: the robot keeps listening, silently
            assert seen.count("audio_started") == 0
            mic.play(EspeakTTS("en-us", 160, 50).synthesize("Hello robot.").resampled(SPEECH_RATE_HZ))
            await seen.reached("turn_done", 1)
            camera.unplug()  # no more frames, then nobody in front for longer than absent_ms
            trigger.on_faces(1e6, [])
            trigger.close()
            await run  # the conversation ended: the robot went back to waiting for someone
    finally:
        run.cancel()
        await asyncio.gather(run, return_exceptions=True)
        await robot.close()
    gestures = [e.gesture for e in seen.events if e.kind == "gesture_started"]
    spoken = [e.text for e in seen.events if e.kind == "audio_started"]
    assert gestures[:1] == ["greeting"] and spoken == ["Hello there."]  # a wave, then only the reply
    assert seen.count("conversation_started") == 1 and trigger.departures == 1
