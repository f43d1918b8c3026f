"""The serial body against the real firmware running in simavr: gestures play and report done.

Skipped with the reason when the firmware or the harness can't be built here.
The simulator may run slower than real time on a loaded machine, so waits
are generous and durations are compared in simulated time (servo pulses).
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from pathlib import Path

import pytest

from botson.body.firmware_sim_body import FirmwareSimBody
from botson.body.gesture import BUILT_IN
from botson.body.library import bundled, load_gesture
from botson.body.timing import time_play
from botson.errors import BotsonError
from botson.events import Event, EventBus, GestureDone, GestureStarted, PoseSent, StageError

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


@pytest.fixture
async def board(built: None) -> AsyncIterator[tuple[FirmwareSimBody, EventBus, list[Event]]]:
    """A started firmware-sim body, its bus and every non-pose event."""
    bus = EventBus()
    events: list[Event] = []
    bus.listen(lambda e: events.append(e) if e.kind != "pose" else None)
    body = FirmwareSimBody(bus, build=False, reply_timeout_s=3.0)
    await body.start()
    if not body.available:
        await body.close()
        pytest.skip(f"firmware simulator did not start: {[e for e in events if isinstance(e, StageError)]}")
    yield body, bus, events
    await body.close()


async def test_every_builtin_gesture_plays_and_reports_done(board: tuple[FirmwareSimBody, EventBus, list[Event]]) -> None:
    body, bus, events = board
    poses: list[PoseSent] = []
    bus.listen(lambda e: poses.append(e) if isinstance(e, PoseSent) else None)
    assert body.firmware
    for seed, name in enumerate(BUILT_IN):
        assert await body.play(name, seed=seed), name
        assert not await body.play("happy"), "BUSY while a gesture plays"
        assert await body.wait_idle(WAIT_S), name
    assert [e.gesture for e in events if isinstance(e, GestureDone)] == list(BUILT_IN)
    assert [e.gesture for e in events if isinstance(e, GestureStarted)] == list(BUILT_IN)
    assert not [e for e in events if isinstance(e, StageError)]
    assert any(p.angles_deg["right_arm"] != 90 or p.angles_deg["left_arm"] != 90 for p in poses), "poses read back"
    assert (await body.command("STATUS") or "").startswith("STATUS state=idle angles=90,90,90,90,90,90,90")


async def test_a_streamed_host_gesture_plays_as_its_table(board: tuple[FirmwareSimBody, EventBus, list[Event]]) -> None:
    body, bus, events = board
    body.stream_builtins = True
    timing = await time_play(body, bus, "greeting", seed=21, timeout_s=WAIT_S)
    assert timing.wall_ms is not None and timing.table_ms is not None
    assert timing.simulated_ms is not None and timing.simulated_ms >= 0.9 * timing.table_ms
    assert not [e for e in events if isinstance(e, StageError)], "no watchdog, no refusal"


async def test_a_gesture_authored_on_the_host_plays_without_reflashing(
    board: tuple[FirmwareSimBody, EventBus, list[Event]], tmp_path: Path
) -> None:
    body, _, events = board
    path = tmp_path / "nod.json"
    path.write_text(json.dumps({"name": "nod", "moves": [
        {"oscillate": {"neck": {"amplitude": 30, "offset": 90, "phase_deg": 0}}, "period_ms": 600, "cycles": [2, 2]},
        {"to": "rest", "ms": 300},
    ]}), encoding="utf-8")
    body.library = {**bundled(), "nod": load_gesture(path)}
    assert await body.play("nod", seed=1)
    assert await body.wait_idle(WAIT_S)
    assert [e.gesture for e in events if isinstance(e, GestureDone)] == ["nod"]
    neck = [f.us[6] for f in body.pulses() if f.us[6] is not None]
    assert max(neck) > 1500 + 25 * 2000 / 180 and min(neck) < 1500 - 25 * 2000 / 180


async def test_the_board_going_away_mid_gesture_means_voice_only(board: tuple[FirmwareSimBody, EventBus, list[Event]]) -> None:
    body, _, events = board
    assert await body.play("dance", seed=4)
    await asyncio.to_thread(body.unplug)
    assert await body.wait_idle(10)
    for _ in range(100):
        if not body.available:
            break
        await asyncio.sleep(0.05)
    assert not body.available and not await body.play("happy")
    assert len([e for e in events if isinstance(e, StageError) and "voice-only" in e.message]) == 1
