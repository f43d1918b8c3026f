"""Composed gestures, however wrong, never drive a pulse outside a joint's limit or past the speed limit (simavr).

Wrong composed gestures are checked (clamped, slowed) and streamed to the real
firmware as KF lines; their servo pulses are read back in simulated time.
"""

from __future__ import annotations

import pytest

from botson.body.check import check_gesture_value
from botson.body.joints import LIMITS_DEG, MAX_SPEED_DEG_S

from .helpers import Board
from .test_gestures_match_sim import MOTION_TICK_MS, joint_samples
from .test_library_gestures import GESTURE_WAIT_S, capture_after

WRONG = {
    "too_fast": [{"ms": 0, "right_arm": 180, "left_arm": 0}, {"ms": 10, "right_arm": 0, "left_arm": 180}],
    "past_limits": [{"ms": 200, "neck": 150, "left_foot": 50, "right_leg": 140}, {"ms": 100, "neck": 30}],
}


@pytest.mark.parametrize("case", sorted(WRONG))
def test_a_wrong_composed_gesture_plays_inside_the_limits(idle_board: Board, case: str) -> None:
    verdict = check_gesture_value(WRONG[case])
    assert verdict.verdict in ("slowed", "clamped"), verdict.as_dict()
    seen = len(idle_board.sim.pulses())
    for frame in verdict.frames:
        assert idle_board.link.command(f"KF {frame.ms} " + " ".join(map(str, frame.angles))) == "OK kf"
    assert idle_board.link.command("KF END") == "OK kf end"
    assert idle_board.link.wait_for("DONE ", GESTURE_WAIT_S) == "DONE stream"
    samples = joint_samples(capture_after(idle_board, seen, case))
    for joint, (low, high) in enumerate(LIMITS_DEG.values()):
        track = [(t_ms, angle) for j, t_ms, angle in samples if j == joint]
        assert all(low - 0.2 <= angle <= high + 0.2 for _, angle in track), (case, joint)
        for (t0_ms, a0), (t1_ms, a1) in zip(track, track[1:], strict=False):
            assert abs(a1 - a0) <= MAX_SPEED_DEG_S * (t1_ms - t0_ms + MOTION_TICK_MS) / 1000 + 0.2, (case, joint)
