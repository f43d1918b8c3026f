"""Commanded poses show on the simulated servo pins as the right pulse widths, within limits and speed."""

from __future__ import annotations

import random
import time

import pytest

from botson.firmware.pulses import expected_pulse_us

from .helpers import REST_WAIT_S, Board

TOLERANCE_US = 12.0
POSES = [
    [90, 90, 90, 90, 90, 90, 90],
    [60, 120, 50, 130, 0, 180, 45],
    [120, 60, 130, 50, 180, 0, 135],
    [75, 105, 70, 110, 45, 135, 100],
    [0, 0, 0, 0, 0, 0, 0],          # below every limit: clamped
    [180, 180, 180, 180, 180, 180, 180],  # above the feet, legs and neck limits: clamped
    *[[random.Random(seed).randint(0, 180) for _ in range(7)] for seed in range(2)],
]


def _settled_widths(board: Board, pose: list[int]) -> list[float]:
    """Command a pose, wait for DONE pose, and return the median measured width per joint."""
    assert board.link.command("POSE 0 " + " ".join(map(str, pose))) == "OK pose"
    board.link.wait_for("DONE pose", REST_WAIT_S)
    frames = board.frames_after_now(count=5)
    widths = []
    for joint in range(7):
        values = sorted(w for f in frames if (w := f.us[joint]) is not None)
        assert values, f"joint {joint} sent no pulse"
        widths.append(values[len(values) // 2])
    return widths


@pytest.mark.parametrize("pose", POSES, ids=lambda p: "-".join(map(str, p)))
def test_pose_shows_as_pulse_widths(board: Board, pose: list[int]) -> None:
    board.link.command("STOP")
    widths = _settled_widths(board, pose)
    for joint, (angle, measured) in enumerate(zip(pose, widths, strict=True)):
        expected = expected_pulse_us(joint, angle)
        assert abs(measured - expected) <= TOLERANCE_US, f"joint {joint} at {angle}: {measured} us, want {expected}"


def test_no_joint_moves_faster_than_the_speed_limit(board: Board) -> None:
    board.link.command("STOP")
    _settled_widths(board, [60, 60, 50, 50, 0, 0, 45])
    seen = len(board.sim.pulses())
    assert board.link.command("POSE 0 120 120 130 130 180 180 135") == "OK pose"
    board.link.wait_for("DONE pose", REST_WAIT_S)
    board.frames_after_now(count=2)
    frames = board.sim.pulses()[seen:]
    arm = [f.us[4] for f in frames if f.us[4] is not None]
    window = 5  # frames: 100 ms, so the 5 ms motion tick's phase matters little
    steps = [abs(b - a) for a, b in zip(arm, arm[window:], strict=False)]
    allowed_us = 300 * (window * 0.020 + 0.006) * 2000 / 180  # 300 deg/s, one tick of slack
    assert max(steps) <= allowed_us + TOLERANCE_US, max(steps)
    assert arm[-1] - arm[0] > 1900, "the arm did not cross its range"


def test_servos_detach_when_idle_at_rest_and_come_back_on_motion(idle_board: Board) -> None:
    link = idle_board.link
    deadline = time.monotonic() + 20.0
    while "attached=1" in link.command("STATUS"):
        assert time.monotonic() < deadline, "servos never detached"
        time.sleep(0.2)
    count = len(idle_board.sim.pulses())
    time.sleep(0.3)
    assert len(idle_board.sim.pulses()) <= count + 1, "pulses still sent while detached"
    assert link.command("POSE 100 80 90 90 90 90 90 90") == "OK pose"
    assert "attached=1" in link.command("STATUS")
    link.wait_for("DONE pose", REST_WAIT_S)
    assert idle_board.frames_after_now(count=2)


@pytest.mark.parametrize(("offset_deg", "shortest_ms", "longest_ms"), [(6, 0, 100), (60, 360, 460)])
def test_a_move_to_rest_lasts_what_its_distance_needs(idle_board: Board, offset_deg: int,
                                                      shortest_ms: float, longest_ms: float) -> None:
    """REST from a few degrees away (a gesture cut as the voice ends) is back at once; from far it eases in 400 ms."""
    link = idle_board.link
    arm = 4  # left_arm: 0..180, so neither pose is clamped
    held_us = expected_pulse_us(arm, 90 + offset_deg)
    assert link.command(f"POSE 0 90 90 90 90 {90 + offset_deg} 90 90") == "OK pose"
    link.wait_for("DONE pose", REST_WAIT_S)
    idle_board.frames_after_now(count=2)
    seen = len(idle_board.sim.pulses())
    assert link.command("REST") == "OK rest"
    link.wait_for("DONE rest", REST_WAIT_S)
    idle_board.frames_after_now(count=2)
    frames = idle_board.sim.pulses()[seen - 1:]
    last_held = max(f.t_ms for f in frames if f.us[arm] is not None and abs(f.us[arm] - held_us) <= 3)
    first_rest = min(f.t_ms for f in frames if f.us[arm] is not None and abs(f.us[arm] - 1500) <= 3)
    assert shortest_ms <= first_rest - last_held <= longest_ms, first_rest - last_held
