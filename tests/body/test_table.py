"""The gesture table algorithm the firmware shares: integer rounding, draw order, timing without drift."""

from __future__ import annotations

from dataclasses import replace

import pytest

from botson.body.gesture import BUILT_IN
from botson.body.joints import MAX_SPEED_DEG_S
from botson.body.library import bundled
from botson.body.table import GESTURE_SPEED_DEG_S, XorShift32, div_round, draw, expand


def test_rounding_is_half_away_from_zero_like_the_c_code() -> None:
    assert [div_round(n, 10) for n in (15, 14, -14, -15, 0)] == [2, 1, -1, -2, 0]


def test_the_generator_is_xorshift32_with_the_firmwares_seeding() -> None:
    rng = XorShift32(0)
    state = 0x9E3779B9
    for _ in range(5):
        state ^= (state << 13) & 0xFFFFFFFF
        state ^= state >> 17
        state ^= (state << 5) & 0xFFFFFFFF
    assert rng.next() == (state >> 8) & 0xFFFF
    assert XorShift32(65536 + 3).next() == XorShift32(3).next(), "seeds are 16 bits"


@pytest.mark.parametrize("name", BUILT_IN)
def test_the_side_is_drawn_even_when_a_gesture_never_mirrors(name: str) -> None:
    table = bundled()[name].table
    fixed = replace(table, mirror=False)
    for seed in range(20):
        free, held = draw(table, seed), draw(fixed, seed)
        assert not held.mirrored
        assert (free.amplitude_pct, free.timing_pct, free.cycles) == (held.amplitude_pct, held.timing_pct, held.cycles)


@pytest.mark.parametrize("name", BUILT_IN)
def test_timing_scales_the_running_total_so_rounding_never_adds_up(name: str) -> None:
    table = bundled()[name].table
    for seed in range(20):
        small = replace(draw(table, seed), amplitude_pct=10)  # slow enough that no frame is lengthened
        nominal_ms = sum(ms for ms, _ in expand(table, replace(small, timing_pct=100)))
        scaled = expand(table, small)
        assert sum(ms for ms, _ in scaled) == div_round(nominal_ms * small.timing_pct, 100)
        assert len(scaled) > 8


def test_gestures_are_planned_below_the_firmware_speed_limit() -> None:
    assert GESTURE_SPEED_DEG_S < MAX_SPEED_DEG_S
