"""The eyes' neck verb through the body protocol: look() sends NECK to the real firmware in simavr."""

from __future__ import annotations

import asyncio
import re

import pytest

from botson.body.firmware_sim_body import FirmwareSimBody
from botson.body.none import NoBody
from botson.body.sim import SimBody
from botson.errors import BotsonError
from botson.events import EventBus

WAIT_S = 60.0


@pytest.fixture(scope="module")
def built() -> None:
    """Build the firmware and harness once, or skip saying why."""
    try:
        from botson.firmware.build import build_firmware, build_harness

        build_firmware()
        build_harness()
    except (ImportError, BotsonError) as exc:
        pytest.skip(f"firmware simulator not available: {exc}")


async def _neck_of(body: FirmwareSimBody) -> int:
    """The neck angle STATUS reports."""
    reply = await body.command("STATUS") or ""
    match = re.search(r"angles=(?:\d+,){6}(\d+)", reply)
    assert match, reply
    return int(match.group(1))


async def test_look_turns_the_firmware_neck_and_a_gesture_refuses_it(built: None) -> None:
    body = FirmwareSimBody(EventBus(), seed=1, build=False)
    await body.start()
    try:
        assert body.available and body.proto == 2
        assert await body.look(118, ms=100)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + WAIT_S
        while await _neck_of(body) != 118:
            assert loop.time() < deadline, "the neck never reached 118"
            await asyncio.sleep(0.05)
        assert await body.play("happy", seed=1)
        assert not await body.look(70), "a gesture owns the neck"
        assert await body.wait_idle(WAIT_S)
        assert await body.look(70)
    finally:
        await body.close()


async def test_the_sim_body_turns_its_neck_and_no_body_refuses() -> None:
    bus = EventBus()
    sim = SimBody(bus, time_scale=0.05)
    assert await sim.look(200) and sim.angles()["neck"] == 135, "clamped to the neck's limit"
    assert await sim.play("happy", seed=2)
    assert not await sim.look(100)
    await sim.wait_idle(30)
    assert not await NoBody().look(100)
