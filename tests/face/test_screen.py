"""The face full screen (face.kind = "screen"): the same expressions in colour at the screen's size, on luma's dummy device."""

from __future__ import annotations

import asyncio

import pytest
from luma.core.device import dummy

from botson.config import FaceConfig
from botson.errors import ConfigError, DeviceError
from botson.events import AudioStarted, EventBus, SentimentKnown
from botson.face.display import DisplayFace
from botson.face.draw import draw_face
from botson.face.factory import make_face
from botson.face.state import EXPRESSIONS, FaceState

SCREEN = (800, 480)
"""A 7-inch DSI display."""


def test_every_expression_draws_differently_full_screen_and_fills_it() -> None:
    images = {e: draw_face(FaceState(e), SCREEN, "RGB") for e in EXPRESSIONS}
    assert len({image.tobytes() for image in images.values()}) == len(EXPRESSIONS) - 1  # happy and dance share a face
    for image in images.values():
        left, top, right, bottom = image.getbbox() or (0, 0, 0, 0)
        assert image.size == SCREEN and right - left > SCREEN[0] / 2 and bottom - top > SCREEN[1] / 2


async def test_the_screen_face_follows_the_bus_on_luma_s_dummy_device() -> None:
    bus = EventBus()
    device = dummy(width=SCREEN[0], height=SCREEN[1], mode="RGB")
    face = make_face(FaceConfig(kind="screen", fps=30.0), bus, device=device)
    assert isinstance(face, DisplayFace)
    await face.start()
    bus.emit(SentimentKnown(sentiment="sad"))
    sad = draw_face(FaceState("sad"), SCREEN, "RGB").tobytes()
    for _ in range(500):
        if device.image is not None and device.image.tobytes() == sad:
            break
        await asyncio.sleep(0.01)
    assert device.image is not None and device.image.tobytes() == sad
    bus.emit(AudioStarted(text="Oh.", audio_ms=1000.0, loudness=[1.0] * 20))  # loud: the mouth opens wide
    speaking = draw_face(FaceState("sad", mouth_open=1.0), SCREEN, "RGB").tobytes()
    for _ in range(500):
        if device.image.tobytes() == speaking:
            break
        await asyncio.sleep(0.01)
    assert device.image.tobytes() == speaking and face.frames() >= 2
    await face.close()


def test_a_missing_framebuffer_is_one_line_naming_it() -> None:
    with pytest.raises(DeviceError, match=r"face.kind = 'screen': no usable framebuffer /dev/fb7 \("):
        make_face(FaceConfig(kind="screen", framebuffer="/dev/fb7"), EventBus())
    with pytest.raises(ConfigError, match=r"face.framebuffer = '/tmp/screen': allowed values are /dev/fb0, /dev/fb1"):
        make_face(FaceConfig(kind="screen", framebuffer="/tmp/screen"), EventBus())
