"""The serial body against a fake board on a pty: banner, timeouts, BUSY, streaming, unplug and replug."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator

import pytest

from botson.body.serial_body import SerialBody
from botson.events import Event, EventBus, GestureDone, GestureStarted, PoseSent, StageError
from .fake_board import FakeBoard


@pytest.fixture
def board() -> Iterator[FakeBoard]:
    """A fresh fake board; closed after the test."""
    fake = FakeBoard(time_scale=0.5)
    yield fake
    fake.close()


def recorder(bus: EventBus) -> list[Event]:
    """Every event on the bus, in order."""
    events: list[Event] = []
    bus.listen(events.append)
    return events


async def test_connects_after_banner_and_plays_builtin(board: FakeBoard) -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SerialBody(bus, board.port, banner_timeout_s=3)
    await body.start()
    assert body.available and body.firmware == "0.0.0-fake"
    assert await body.play("greeting", seed=42)
    assert await body.wait_idle(5)
    assert "PLAY greeting 42" in board.received()
    kinds = [type(e) for e in events]
    assert kinds.index(GestureStarted) < kinds.index(GestureDone)
    assert any(isinstance(e, PoseSent) for e in events)
    await body.close()


async def test_busy_while_playing(board: FakeBoard) -> None:
    body = SerialBody(EventBus(), board.port)
    await body.start()
    assert await body.play("dance", seed=1)
    assert not await body.play("happy", seed=2)
    assert await body.wait_idle(5)
    assert await body.play("happy", seed=2)
    assert await body.wait_idle(5)
    await body.close()
