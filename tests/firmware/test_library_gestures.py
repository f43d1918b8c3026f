"""The library's gestures beyond the paper's five, in the real firmware (simavr) from firmware/gestures.h.

One seeded play of each: the board plans the simulated body's duration, its
servo pulses reach the same extremes per joint as the simulated body's
keyframes, and no pulse leaves its joint's limit or moves faster than the
speed limit. (The sample-by-sample trajectory match of the five is
test_gestures_match_sim.py; the new tables run through the same code.)
"""

from __future__ import annotations

import time

import pytest

from botson.body.gesture import BUILT_IN, duration_ms
from botson.body.joints import LIMITS_DEG, MAX_SPEED_DEG_S
from botson.body.library import bundled
from botson.firmware.sim import PulseFrame

from .helpers import Board, is_moving, since_attached
from .test_gestures_match_sim import GESTURE_WAIT_S, MOTION_TICK_MS, joint_samples

LIBRARY = sorted(name for name in bundled() if name not in BUILT_IN)
FIRST_HALF = LIBRARY[::2]
"""This file plays every other gesture; test_library_gestures_more.py the rest (each file under a minute)."""
EXTREME_SLACK_DEG = 1.5
"""A 20 ms pulse frame may miss a keyframe's extreme by a fraction of the sampling interval."""


def test_the_library_has_more_than_the_paper_s_five() -> None:
    assert len(LIBRARY) >= 10, LIBRARY


def play_and_capture(board: Board, name: str, seed: int) -> tuple[str, list[PulseFrame]]:
    """PLAY name seed; its OK line and the pulse frames of the play, once the pulse file shows it whole.

    The harness's pulse file may lag the board by a whole gesture under load, so
    the frames are read until they hold motion followed by a few rest frames."""
    seen = len(board.sim.pulses())
    ok = board.link.command(f"PLAY {name} {seed}")
    assert board.link.wait_for("DONE ", GESTURE_WAIT_S) == f"DONE {name}"
    return ok, capture_after(board, seen, name)


def capture_after(board: Board, seen: int, name: str) -> list[PulseFrame]:
    """The pulse frames of the motion after frame `seen`, once the file holds it and a few rest frames."""
    deadline = time.monotonic() + GESTURE_WAIT_S
    while time.monotonic() < deadline:
        frames = since_attached(board.sim.pulses()[seen:])
        moving = [i for i, frame in enumerate(frames) if is_moving(frame)]
        if moving and len(frames) - moving[-1] > 3:
            first = max((i for i in range(moving[0]) if not is_moving(frames[i])), default=0)
            return frames[first : moving[-1] + 2]
        time.sleep(0.1)
    raise AssertionError(f"{name}: the pulse file never showed the play")


@pytest.mark.parametrize("name", FIRST_HALF)
def test_the_board_plays_each_library_gesture_to_its_extremes_and_within_limits(idle_board: Board, name: str) -> None:
    check_one_play(idle_board, name)


def check_one_play(idle_board: Board, name: str) -> None:
    """One seeded play: the host's planned duration, the sim's extremes per joint, limits and speed."""
    seed = 500 + LIBRARY.index(name)
    frames_expected = bundled()[name].keyframes(seed)
    ok, frames = play_and_capture(idle_board, name, seed)
    assert ok == f"OK play {name} {seed} ms={duration_ms(frames_expected)}"
    samples = joint_samples(frames)
    for joint, (low, high) in enumerate(LIMITS_DEG.values()):
        track = [(t_ms, angle) for j, t_ms, angle in samples if j == joint]
        planned = [frame.angles[joint] for frame in frames_expected]
        assert abs(min(a for _, a in track) - min(planned)) <= EXTREME_SLACK_DEG, (name, joint)
        assert abs(max(a for _, a in track) - max(planned)) <= EXTREME_SLACK_DEG, (name, joint)
        assert all(low - 0.2 <= angle <= high + 0.2 for _, angle in track), (name, joint)
        for (t0_ms, a0), (t1_ms, a1) in zip(track, track[1:], strict=False):
            assert abs(a1 - a0) <= MAX_SPEED_DEG_S * (t1_ms - t0_ms + MOTION_TICK_MS) / 1000 + 0.2, (name, joint, t0_ms)
