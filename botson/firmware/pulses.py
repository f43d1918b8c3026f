"""The firmware's angle → pulse mapping and joint limits, read from its one header table.

pulse_us = 500 + (angle_deg + trim_deg) * 2000 / 180, with angle + trim kept
inside the joint's limit (docs/protocol.md).
"""

from __future__ import annotations

import re
from functools import cache

from botson.firmware.build import firmware_dir

MIN_PULSE_US = 500
MAX_PULSE_US = 2500


def _header_array(text: str, name: str) -> tuple[int, ...]:
    """The values of `static const uint8_t NAME[JOINT_COUNT] = {...};` in a C header."""
    match = re.search(rf"{name}\[JOINT_COUNT\]\s*=\s*\{{([^}}]*)\}}", text)
    if not match:
        raise ValueError(f"{name} not found in servo_pins.h")
    return tuple(int(v) for v in match.group(1).split(","))


@cache
def joint_limits_deg() -> tuple[tuple[int, int], ...]:
    """(lowest, highest) angle per joint in firmware order, from firmware/servo_pins.h."""
    text = (firmware_dir() / "servo_pins.h").read_text()
    lows, highs = _header_array(text, "JOINT_MIN_DEG"), _header_array(text, "JOINT_MAX_DEG")
    return tuple(zip(lows, highs, strict=True))


def clamp_deg(joint: int, angle_deg: float) -> float:
    """An angle held inside its joint's limit, as the firmware clamps every target."""
    low, high = joint_limits_deg()[joint]
    return min(max(angle_deg, low), high)


def expected_pulse_us(joint: int, angle_deg: float, trim_deg: int = 0) -> float:
    """The pulse width the firmware commands for a joint at an angle with a trim."""
    return MIN_PULSE_US + clamp_deg(joint, clamp_deg(joint, angle_deg) + trim_deg) * 2000 / 180
