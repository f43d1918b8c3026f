"""The simulated body follows the firmware's semantics: accept, BUSY, limits, speed, rest, done."""

from __future__ import annotations

import asyncio

import pytest

from botson.body.factory import make_body
from botson.body.gesture import BUILT_IN, Keyframe, duration_ms
from botson.body.joints import LIMITS_DEG, MAX_SPEED_DEG_S, REST_ANGLES
from botson.body.library import bundled
from botson.body.motion import plan
from botson.body.none import NoBody
from botson.body.sim import SimBody
from botson.errors import ConfigError
from botson.events import Event, EventBus, GestureDone, GestureStarted, PoseSent, StageError

FAST = 0.1
"""time_scale for tests: the body plays ten times faster than real time."""


def recorder(bus: EventBus) -> list[Event]:
    """Every event on the bus, in order."""
    events: list[Event] = []
    bus.listen(events.append)
    return events


async def test_plays_a_gesture_start_to_done_and_ends_at_rest() -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SimBody(bus, time_scale=FAST)
    await body.start()
    assert await body.play("greeting", seed=9, turn=3)
    assert await body.wait_idle(10)
    assert body.played() == ["greeting"]
    assert set(body.angles().values()) == {90.0}
    started = [e for e in events if isinstance(e, GestureStarted)]
    done = [e for e in events if isinstance(e, GestureDone)]
    assert len(started) == len(done) == 1 and started[0].turn == done[0].turn == 3
    poses = [e for e in events if isinstance(e, PoseSent) and started[0].at_ms <= e.at_ms <= done[0].at_ms]
    assert len(poses) >= len(bundled()["greeting"].keyframes(9)) / 2
    arm_swing = max(abs(p.angles_deg[arm] - 90) for p in poses for arm in ("left_arm", "right_arm"))
    assert arm_swing >= 45


async def test_busy_while_a_gesture_plays() -> None:
    body = SimBody(EventBus(), time_scale=FAST)
    assert await body.play("dance", seed=1)
    assert not await body.play("happy")
    assert await body.wait_idle(10)
    assert await body.play("happy")
    await body.close()
    assert body.played() == ["dance", "happy"]


async def test_letters_play_the_paper_gestures() -> None:
    body = SimBody(EventBus(), time_scale=0.02)
    for letter, name in zip("abcde", BUILT_IN, strict=True):
        assert await body.play(letter, seed=0)
        assert await body.wait_idle(10)
        assert body.played()[-1] == name


async def test_limits_clamp_every_target() -> None:
    body = SimBody(EventBus(), time_scale=FAST)
    hostile = [Keyframe(200, (0, 180, 0, 180, 90, 90, 180)), Keyframe(200, (90,) * 7)]
    assert body.play_frames("hostile", hostile)
    assert await body.wait_idle(10)
    for joint, (low, high) in LIMITS_DEG.items():
        seen = [pose[joint] for pose in body.poses()]
        assert low <= min(seen) and max(seen) <= high
    assert min(p["neck"] for p in body.poses()) == 90 and max(p["neck"] for p in body.poses()) == 135


async def test_speed_limit_stretches_a_too_fast_move() -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SimBody(bus, time_scale=1.0, rate_hz=50)
    assert body.play_frames("snap", [Keyframe(0, (90, 90, 90, 90, 180, 90, 90)), Keyframe(0, (90,) * 7)])
    assert await body.wait_idle(10)
    start = next(e for e in events if isinstance(e, GestureStarted)).at_ms
    done = next(e for e in events if isinstance(e, GestureDone)).at_ms
    assert done - start >= 2 * 90 / MAX_SPEED_DEG_S * 1000 * 0.95
    arm = [e.angles_deg["left_arm"] for e in events if isinstance(e, PoseSent)]
    peak = arm.index(max(arm))
    assert arm[: peak + 1] == sorted(arm[: peak + 1]) and arm[peak:] == sorted(arm[peak:], reverse=True)


def test_the_plan_stretches_moves_to_the_speed_limit_and_clamps() -> None:
    segments = plan(REST_ANGLES, [Keyframe(0, (90, 90, 90, 90, 180, 90, 90)), Keyframe(1000, (90, 90, 90, 90, 90, 90, 0))])
    assert segments[0].duration_s == pytest.approx(90 / MAX_SPEED_DEG_S)
    assert segments[1].end[6] == LIMITS_DEG["neck"][0] and segments[1].duration_s == 1.0
    assert segments[0].at(0.15)[4] == pytest.approx(135)


async def test_rest_interrupts_and_returns_to_rest() -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SimBody(bus, time_scale=0.5)
    assert await body.play("dance", seed=2)
    await asyncio.sleep(0.3)
    await body.rest()
    assert not body.busy and set(body.angles().values()) == {90.0}
    assert [e.gesture for e in events if isinstance(e, GestureDone)] == ["dance"]


async def test_unknown_gesture_is_refused_with_an_error_event() -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SimBody(bus)
    assert not await body.play("moonwalk")
    assert any(isinstance(e, StageError) and "moonwalk" in e.message for e in events)


async def test_body_seed_makes_plays_reproducible() -> None:
    first, second = SimBody(EventBus(), seed=11, time_scale=0.02), SimBody(EventBus(), seed=11, time_scale=0.02)
    for body in (first, second):
        for name in ("happy", "happy"):
            assert await body.play(name)
            assert await body.wait_idle(10)
    assert first.played() == second.played()
    assert [p for p in first.poses()[-1:]] == [p for p in second.poses()[-1:]]


async def test_sim_duration_matches_its_table() -> None:
    bus = EventBus()
    events = recorder(bus)
    body = SimBody(bus, time_scale=0.2)
    assert await body.play("serious", seed=4)
    assert await body.wait_idle(10)
    start = next(e for e in events if isinstance(e, GestureStarted)).at_ms
    done = next(e for e in events if isinstance(e, GestureDone)).at_ms
    table_ms = duration_ms(bundled()["serious"].keyframes(4)) * 0.2
    assert done - start >= table_ms * 0.98


async def test_factory_makes_each_body_and_refuses_unknown_schemes() -> None:
    bus = EventBus()
    assert isinstance(make_body("sim://", bus), SimBody)
    nobody = make_body("none://", bus)
    assert isinstance(nobody, NoBody) and not nobody.available
    assert not await nobody.play("happy") and await nobody.wait_idle(0.1)
    serial = make_body("serial:///dev/ttyACM9?baud=57600", bus)
    assert serial.port == "/dev/ttyACM9" and serial.baud == 57600  # type: ignore[attr-defined]
    assert make_body("serial://auto", bus).port == "auto"  # type: ignore[attr-defined]
    assert make_body("firmware-sim://", bus).name == "firmware-sim"
    assert make_body("firmware-sim", bus).name == "firmware-sim"
    assert make_body("sim://", bus, seed=-1).seed is None  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match="allowed values are sim://, none://"):
        make_body("bluetooth://robot", bus)
