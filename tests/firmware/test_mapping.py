"""The firmware's header table and pulse mapping as Python reads them (no simulator needed)."""

from __future__ import annotations

import re

import pytest

from botson.firmware.build import firmware_dir
from botson.firmware.pulses import expected_pulse_us, joint_limits_deg
from botson.firmware.sim import parse_pulses


def test_header_limits_match_the_protocol_doc_and_the_host() -> None:
    from botson.body.base import JOINTS
    from botson.body.joints import LIMITS_DEG

    doc = (firmware_dir().parent / "docs" / "protocol.md").read_text()
    rows = re.findall(r"\|\s*(\d)\s*\|\s*(\w+)\s*\|\s*(\d+)\.\.(\d+)\s*\|", doc)
    assert [(int(lo), int(hi)) for _, _, lo, hi in rows] == list(joint_limits_deg())
    assert [name for _, name, _, _ in rows] == list(JOINTS)
    assert [LIMITS_DEG[joint] for joint in JOINTS] == list(joint_limits_deg())


@pytest.mark.parametrize(
    ("joint", "angle", "trim", "pulse_us"),
    [(4, 0, 0, 500), (4, 90, 0, 1500), (4, 180, 0, 2500), (0, 0, 0, 500 + 60 * 2000 / 180),
     (0, 90, 10, 500 + 100 * 2000 / 180), (0, 120, 10, 500 + 120 * 2000 / 180), (6, 90, -30, 500 + 60 * 2000 / 180)],
)
def test_pulse_mapping_clamps_angle_and_trim_to_the_joint(joint: int, angle: int, trim: int, pulse_us: float) -> None:
    assert expected_pulse_us(joint, angle, trim) == pytest.approx(pulse_us)


def test_pulse_log_parsing_skips_a_partly_written_line() -> None:
    text = '{"t_ms": 20.0, "us": [1500.1, 1500, 1500, 1500, 1500, 1500, null]}\n{"t_ms": 40.0, "us": [15'
    frames = parse_pulses(text)
    assert len(frames) == 1 and frames[0].t_ms == 20.0 and frames[0].us[6] is None
