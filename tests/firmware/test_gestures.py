"""The five built-in gestures in the real firmware: each plays, reports DONE, ends at rest, seeded."""

from __future__ import annotations

import re

import pytest

from botson.firmware.measure import moving_span_ms

from .helpers import Board, since_attached

GESTURE_WAIT_S = 20.0
"""Tables last 1.4..2.5 s (+15 % timing); the simulation may run slower than real time."""
GESTURES = [("a", "greeting"), ("b", "happy"), ("c", "sad"), ("d", "serious"), ("e", "dance")]


@pytest.mark.parametrize(("letter", "name"), GESTURES)
def test_each_letter_plays_its_gesture_on_time_and_returns_to_rest(idle_board: Board, letter: str, name: str) -> None:
    link = idle_board.link
    seen = len(idle_board.sim.pulses())
    ok = link.command(letter)
    match = re.fullmatch(rf"OK play {name} (\d+) ms=(\d+)", ok)
    assert match, ok
    assert link.wait_for("DONE ", GESTURE_WAIT_S) == f"DONE {name}"
    assert link.command("STATUS") == "STATUS state=idle angles=90,90,90,90,90,90,90 attached=1"
    idle_board.frames_after_now(count=2)
    span_ms = moving_span_ms(since_attached(idle_board.sim.pulses()[seen:]))
    planned_ms = int(match.group(2))
    # simulated time, so the machine's load doesn't matter; 20 ms frames and the speed limit do
    assert 0.9 * planned_ms <= span_ms <= 1.1 * planned_ms + 60, (span_ms, planned_ms)


def test_same_seed_same_plan_and_seeds_vary_it(idle_board: Board) -> None:
    link = idle_board.link
    plans = []
    for seed in (42, 42, 7, 8):
        plans.append(link.command(f"PLAY greeting {seed}"))
        assert link.command("STOP") == "OK stop"
        idle_board.settle()
    assert plans[0] == plans[1] == "OK play greeting 42 ms=" + plans[0].split("ms=")[1]
    durations = {p.split("ms=")[1] for p in plans}
    assert len(durations) >= 2, plans


def test_gesture_started_away_from_rest_still_ends_at_rest(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("POSE 0 70 110 60 120 30 150 60") == "OK pose"
    link.wait_for("DONE pose", GESTURE_WAIT_S)
    assert link.command("PLAY happy 9").startswith("OK play happy 9")
    assert link.wait_for("DONE ", GESTURE_WAIT_S) == "DONE happy"
    assert "angles=90,90,90,90,90,90,90" in link.command("STATUS")


def test_seeds_wave_with_either_arm(idle_board: Board) -> None:
    link = idle_board.link
    sides = set()
    for seed in (1, 2):  # with this firmware's generator: right, then left
        assert link.command(f"PLAY greeting {seed}").startswith("OK play greeting")
        frames = idle_board.frames_after_now(count=20)
        assert link.command("STOP") == "OK stop"
        idle_board.settle()
        left, right = (max(abs(w - 1500) for f in frames if (w := f.us[j]) is not None) for j in (4, 5))
        assert max(left, right) > 300, (left, right)
        sides.add("left" if left > right else "right")
    assert sides == {"left", "right"}
