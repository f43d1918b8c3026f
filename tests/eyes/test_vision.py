"""Vision input: the frame goes to a vision model as an image part (the reference server records it);
the embedded text model gets one line from the detector; the history never keeps a frame."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator
from pathlib import Path

import pytest

from botson.bench.reference_server import ReferenceServer
from botson.body.sim import SimBody
from botson.brain.brain import Brain
from botson.brain.scripted import ScriptedBackend
from botson.config import load_config
from botson.conversation import build_robot
from botson.events import EventBus, SpeechEnded
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker

REPLY = '{"Sentiment": "happy", "Response": "I see you."}'
KEY_ENV = "BOTSON_TEST_VISION_KEY"


@pytest.fixture()
def server() -> Iterator[ReferenceServer]:
    with ReferenceServer(ttft_ms=0, tokens_per_s=10_000) as running:
        yield running


def _robot(video: Path, server: ReferenceServer, vision: bool):  # type: ignore[no-untyped-def]
    config = load_config(overrides={
        "eyes.camera": f"video:{video}", "eyes.fps": 30.0, "brain.vision": vision, "voice.tts": "espeak",
        "brain.model": "openai:botson-reference", "brain.base_url": server.base_url,
        "brain.api_key_env": KEY_ENV, "brain.fallback": [],
    })
    bus = EventBus()
    return build_robot(config, load_profile("botson"), speaker=RecordingSpeaker(realtime=False),
                       body=SimBody(bus, time_scale=0.05), bus=bus, with_ears=False)


async def _until_frame(robot) -> None:  # type: ignore[no-untyped-def]
    for _ in range(1500):
        if robot.eyes.frame is not None:
            return
        await asyncio.sleep(0.02)
    raise AssertionError("no frame from the video")


async def test_a_vision_model_gets_the_frame_at_the_end_of_the_turn(face_video: Path, server: ReferenceServer,
                                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KEY_ENV, "test")
    robot = _robot(face_video, server, vision=True)
    await robot.start()
    await _until_frame(robot)
    robot.bus.emit(SpeechEnded())
    await robot.reply_to_text("What do you see?")
    await robot.close()
    assert server.images == ["image/jpeg"]
    content = server.requests[-1]["messages"][-1]["content"]
    assert content[0] == {"type": "text", "text": "What do you see?"}
    assert all(isinstance(m["content"], str) for m in robot.brain.history.exchanges[-1]), "no frame in the history"


async def test_without_brain_vision_no_image_is_sent(face_video: Path, server: ReferenceServer,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(KEY_ENV, "test")
    robot = _robot(face_video, server, vision=False)
    await robot.start()
    await _until_frame(robot)
    await robot.reply_to_text("Hello there")
    await robot.close()
    assert server.images == []
    assert server.requests[-1]["messages"][-1]["content"].endswith("Hello there")


async def test_the_embedded_model_gets_one_line_from_the_detector_instead() -> None:
    backend = ScriptedBackend(name="embedded:smollm2").say(REPLY)
    brain = Brain(load_profile("botson"), [backend])
    brain.sight = lambda: (b"\xff\xd8 a jpeg", "one person in front of you to your left")
    brain.vision = True
    async for _ in brain.respond("Hi"):
        pass
    assert backend.requests[-1][-1] == {"role": "user", "content": "(You see: one person in front of you to your left.) Hi"}
    assert brain.history.exchanges[-1][0]["content"] == "Hi"
