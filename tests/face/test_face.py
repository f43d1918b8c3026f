"""The face: expression from the sentiment, seeded blinks, the mouth with the voice, drawn on luma's dummy OLED."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest
from luma.core.device import dummy

from botson.audio import Audio
from botson.config import FaceConfig, load_config
from botson.errors import ConfigError
from botson.events import (
    LOUDNESS_FRAME_MS,
    AudioEnded,
    AudioStarted,
    EventBus,
    FacesSeen,
    SentimentKnown,
)
from botson.face.display import DisplayFace
from botson.face.draw import draw_face
from botson.face.factory import make_face
from botson.face.state import FaceAnimator, FaceState
from botson.voice.loudness import loudness


def test_the_sentiment_sets_the_expression_and_the_voice_moves_the_mouth() -> None:
    face = FaceAnimator(seed=1)
    face.on_event(SentimentKnown(sentiment="sad"), 0.0)
    assert face.state_at(0.0).expression == "sad" and face.state_at(0.0).mouth_open == 0.0
    face.on_event(AudioStarted(text="Oh no."), 1.0)
    assert len({round(face.state_at(1.0 + k * 0.05).mouth_open, 2) for k in range(10)}) >= 3
    face.on_event(AudioEnded(), 2.0)
    assert face.state_at(2.1).mouth_open == 0.0


def test_the_mouth_follows_the_loudness_of_the_audio_being_played() -> None:
    rate_hz = 16000
    quiet_then_loud = np.concatenate([np.zeros(rate_hz // 10), 16000 * np.ones(rate_hz // 10)]).astype(np.int16)
    levels = loudness(Audio(quiet_then_loud, rate_hz), LOUDNESS_FRAME_MS)
    assert levels == [0.0, 0.0, 1.0, 1.0]
    face = FaceAnimator()
    face.on_event(AudioStarted(text="Hm, yes.", audio_ms=200.0, loudness=levels), 0.0)
    assert face.state_at(0.01).mouth_open == 0.0 and face.state_at(0.15).mouth_open == 1.0
    assert face.state_at(0.25).mouth_open == 0.0  # past the sentence's audio


def test_looking_to_the_robot_s_right_moves_the_eyes_to_the_left_of_the_picture() -> None:
    def eyes_centre_x(gaze_x: float) -> float:
        pixels = np.asarray(draw_face(FaceState(gaze_x=gaze_x)))[:32]  # the upper half: the eyes
        return float(np.nonzero(pixels)[1].mean())

    assert eyes_centre_x(1.0) < eyes_centre_x(0.0) < eyes_centre_x(-1.0)
    face = FaceAnimator()
    face.on_event(FacesSeen(count=1, x=0.9), 0.0)
    assert round(face.state_at(0.0).gaze_x, 2) == 0.8
    face.on_event(FacesSeen(count=0), 1.0)
    assert face.state_at(1.0).gaze_x == 0.0


def test_blinks_come_on_a_seeded_schedule() -> None:
    def shut(seed: int) -> list[int]:
        face = FaceAnimator(seed)
        return [k for k in range(0, 20000, 10) if face.state_at(k / 1000).eyes_open == 0.0]

    assert shut(3) == shut(3) and shut(3) != shut(4)
    assert len(shut(3)) >= 20  # several blinks of 150 ms in 20 s


def test_each_expression_draws_differently_on_a_128x64_oled() -> None:
    images = {e: draw_face(FaceState(e)).tobytes() for e in ("happy", "sad", "serious", "greeting")}
    assert len(set(images.values())) == 4
    assert draw_face(FaceState(mouth_open=0.9)).tobytes() != draw_face(FaceState()).tobytes()
    assert draw_face(FaceState(eyes_open=0.0)).tobytes() != draw_face(FaceState()).tobytes()
    assert draw_face(FaceState(), (128, 64)).size == (128, 64) and draw_face(FaceState(), (800, 480), "RGB").mode == "RGB"


async def test_the_oled_face_follows_the_bus_on_luma_s_dummy_device() -> None:
    bus = EventBus()
    device = dummy(width=128, height=64, mode="1")
    face = make_face(FaceConfig(kind="oled"), bus, device=device)
    assert isinstance(face, DisplayFace)
    await face.start()
    bus.emit(SentimentKnown(sentiment="happy"))
    await asyncio.sleep(0.3)
    happy = device.image.tobytes()
    assert face.frames() >= 2 and happy == draw_face(FaceState("happy"), (128, 64)).tobytes()
    await face.close()


def test_face_kind_is_checked_and_none_makes_no_face() -> None:
    assert make_face(FaceConfig(), EventBus()) is None
    with pytest.raises(ConfigError, match="face.kind = 'hologram': allowed values are none, web, oled, screen"):
        load_config(None, {"face.kind": "hologram"})


def test_a_robot_built_with_face_kind_oled_on_a_machine_without_i2c_says_which_bus() -> None:
    from botson.errors import DeviceError
    from botson.face.oled import oled_device

    with pytest.raises(DeviceError, match="face.kind = 'oled': no I2C bus 9 at address 0x3c"):
        oled_device("ssd1306", 9, 0x3C)
