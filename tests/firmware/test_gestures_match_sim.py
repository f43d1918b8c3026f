"""The firmware's built-in gestures and the simulated body play the same trajectories for a seed.

The board's table (firmware/gestures.h) is generated from the host's gesture
files; both draw and expand it with the same algorithm. Here the real
firmware in simavr plays each gesture with a seed, its servo pulses are read
back as angles in simulated time, and they are compared with the path the
simulated body follows for the same seed (botson.body.motion.plan).
"""

from __future__ import annotations

import statistics

import pytest

from botson.body.gesture import BUILT_IN, duration_ms
from botson.body.joints import LIMITS_DEG, MAX_SPEED_DEG_S, REST_ANGLES
from botson.body.library import bundled
from botson.body.motion import Segment, plan, pose_at
from botson.firmware.gestures_h import built_in_gestures, header_path, render_header
from botson.firmware.sim import PulseFrame

from .helpers import CLEARLY_MOVING_US, Board, is_moving, since_attached

GESTURE_WAIT_S = 30.0
"""Plays last 2 to 6 s; the simulation may run slower than real time on a loaded machine."""
MAX_ERROR_DEG = 3.0
"""Largest plain gap at any sample (measured: at most 1.7 deg, beside 2 CPU hogs)."""
ANGLE_SLACK_DEG = 1.0
TIME_SLACK_MS = 10
"""Every board sample must lie within ANGLE_SLACK_DEG of the sim's path somewhere within
TIME_SLACK_MS of its time: the board moves at 5 ms ticks, its pulses show the last tick, and a
play starts at the tick after the command."""
MEAN_ERROR_DEG = 0.5
SHIFTS_MS = range(-100, 21)
"""Where the play may have started, ms relative to the first frame a degree away from rest: a slow
start (sad) takes up to 61 ms to move a degree, plus a frame; and a frame stamps joint 0's edge, so
a later joint's pulse in it may already show the start. (Anchoring on the first frame 3 us from rest
failed when a serial interrupt stretched a rest pulse 5 us, 100 ms before the play.)"""
COARSE_MS = 5
"""The fit tries every COARSE_MS shift, then every ms around the best."""
FRAME_MS = 20.0
MOTION_TICK_MS = 5.0
"""The firmware steps the servos this often (firmware/config.h)."""


def pulse_angle_deg(pulse_us: float) -> float:
    """The angle a pulse width stands for, with no trim (docs/protocol.md)."""
    return (pulse_us - 500) * 180 / 2000


def joint_samples(frames: list[PulseFrame]) -> list[tuple[int, float, float]]:
    """(joint, simulated ms, angle) for every pulse: joint j's pulse starts when the ones before it end."""
    samples = []
    for frame in frames:
        t_ms = frame.t_ms
        for joint, pulse_us in enumerate(frame.us):
            assert pulse_us is not None, f"joint {joint} sent no pulse at {frame.t_ms} ms"
            samples.append((joint, t_ms, pulse_angle_deg(pulse_us)))
            t_ms += pulse_us / 1000
    return samples


def errors_deg(samples: list[tuple[int, float, float]], segments: list[Segment], start_ms: float) -> list[float]:
    """|board - sim| at every sample, the sim's play starting at start_ms."""
    return [abs(angle - pose_at(segments, max(t_ms - start_ms, 0.0) / 1000)[joint]) for joint, t_ms, angle in samples]


def off_path(samples: list[tuple[int, float, float]], segments: list[Segment], start_ms: float) -> list[tuple[int, float, float]]:
    """The samples farther than ANGLE_SLACK_DEG from the sim's path at every time within TIME_SLACK_MS."""
    def near(joint: int, t_ms: float, angle: float) -> bool:
        return any(
            abs(angle - pose_at(segments, max(t_ms - start_ms + dt_ms, 0.0) / 1000)[joint]) <= ANGLE_SLACK_DEG
            for dt_ms in range(-TIME_SLACK_MS, TIME_SLACK_MS + 1)
        )

    return [(joint, t_ms - start_ms, angle) for joint, t_ms, angle in samples if not near(joint, t_ms, angle)]


def best_start_ms(samples: list[tuple[int, float, float]], segments: list[Segment], first_moving_ms: float) -> float:
    """The start time that fits best (least squares): the command's arrival isn't logged in sim time."""
    def cost(shift_ms: int) -> float:
        return sum(e * e for e in errors_deg(samples, segments, first_moving_ms + shift_ms))

    coarse = min(SHIFTS_MS[::COARSE_MS], key=cost)
    fine = range(max(coarse - COARSE_MS, SHIFTS_MS.start), min(coarse + COARSE_MS + 1, SHIFTS_MS.stop))
    return first_moving_ms + min(fine, key=cost)


def play_on_board(board: Board, name: str, seed: int) -> tuple[str, list[PulseFrame]]:
    """PLAY name seed on the board; its OK line and the pulse frames from the command to rest."""
    link = board.link
    seen = len(board.sim.pulses())
    ok = link.command(f"PLAY {name} {seed}")
    assert link.wait_for("DONE ", GESTURE_WAIT_S) == f"DONE {name}"
    board.frames_after_now(count=3)
    # The board was settled with the file showing rest (Board.settle), so every frame after `seen`
    # is this play's; the first may already move (a frame is written when the next one starts).
    return ok, since_attached(board.sim.pulses()[seen:])


def test_the_checked_in_header_is_generated_from_the_gesture_files() -> None:
    fresh = render_header(built_in_gestures())
    assert header_path().read_text(encoding="utf-8") == fresh, "stale: run python -m botson.firmware.gestures_h"


@pytest.mark.parametrize("name", BUILT_IN)
def test_the_board_plans_the_sims_duration_for_every_seed(idle_board: Board, name: str) -> None:
    link = idle_board.link
    for seed in (0, 1, 2, 4242, 65535):
        ok = link.command(f"PLAY {name} {seed}")
        assert ok == f"OK play {name} {seed} ms={duration_ms(bundled()[name].keyframes(seed))}"
        assert link.command("STOP") == "OK stop"
        idle_board.settle()


@pytest.mark.parametrize(("name", "seed"), [(name, 1000 + 37 * i) for i, name in enumerate(BUILT_IN)])
def test_board_and_sim_follow_the_same_trajectory(idle_board: Board, name: str, seed: int) -> None:
    segments = plan(REST_ANGLES, bundled()[name].keyframes(seed))
    ok, frames = play_on_board(idle_board, name, seed)
    assert ok.startswith(f"OK play {name} {seed} ")
    moving = [f for f in frames if is_moving(f)]
    samples = joint_samples(frames)
    start_ms = best_start_ms(samples, segments, next(f for f in frames if is_moving(f, CLEARLY_MOVING_US)).t_ms)
    errors = errors_deg(samples, segments, start_ms)
    worst = max(range(len(errors)), key=errors.__getitem__)
    where = (ok, "worst (joint, ms from start, deg)", samples[worst][0], samples[worst][1] - start_ms, samples[worst][2],
             "start - first moving ms", start_ms - moving[0].t_ms, "off path", off_path(samples, segments, start_ms)[:5])
    assert statistics.mean(errors) <= MEAN_ERROR_DEG, (statistics.mean(errors), where)
    assert max(errors) <= MAX_ERROR_DEG, (max(errors), where)
    assert off_path(samples, segments, start_ms) == [], (max(errors), where)
    assert moving[-1].t_ms - start_ms >= sum(s.duration_s for s in segments) * 1000 - 2 * FRAME_MS


@pytest.mark.parametrize("name", BUILT_IN)
def test_a_played_gesture_keeps_the_firmware_limits(idle_board: Board, name: str) -> None:
    _, frames = play_on_board(idle_board, name, 31337)
    by_joint: dict[int, list[tuple[float, float]]] = {}
    for joint, t_ms, angle in joint_samples(frames):
        by_joint.setdefault(joint, []).append((t_ms, angle))
    for joint, (low, high) in enumerate(LIMITS_DEG.values()):
        track = by_joint[joint]
        assert all(low - 0.2 <= angle <= high + 0.2 for _, angle in track), (joint, low, high)
        for (t0_ms, a0), (t1_ms, a1) in zip(track, track[1:], strict=False):
            # a pulse shows the position of the last 5 ms motion tick before it
            allowed_deg = MAX_SPEED_DEG_S * (t1_ms - t0_ms + MOTION_TICK_MS) / 1000 + 0.2
            assert abs(a1 - a0) <= allowed_deg, (joint, t0_ms, a0, a1)
