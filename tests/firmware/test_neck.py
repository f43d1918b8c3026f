"""NECK (protocol 2): the neck alone moves for head tracking, the other joints hold, gestures win."""

from __future__ import annotations

import time

import pytest

from botson.firmware.pulses import expected_pulse_us

from .helpers import REST_WAIT_S, Board
from .test_protocol import STATUS_RE

TOLERANCE_US = 12.0


def _wait_status(board: Board, state: str, angles: str) -> str:
    """Poll STATUS until the board reports this state and these angles (generous: the sim may lag)."""
    deadline = time.monotonic() + REST_WAIT_S
    status = ""
    while time.monotonic() < deadline:
        status = board.link.command("STATUS")
        match = STATUS_RE.match(status)
        if match and match.group(1) == state and match.group(2) == angles:
            return status
        time.sleep(0.05)
    raise AssertionError(f"never reached state={state} angles={angles}; last: {status}")


def _median_widths(board: Board) -> list[float]:
    """The median measured pulse width per joint over the next few frames."""
    frames = board.frames_after_now(count=5)
    widths = []
    for joint in range(7):
        values = sorted(w for f in frames if (w := f.us[joint]) is not None)
        assert values, f"joint {joint} sent no pulse"
        widths.append(values[len(values) // 2])
    return widths


def test_neck_moves_the_neck_alone_and_shows_as_its_pulse(idle_board: Board) -> None:
    assert idle_board.link.command("NECK 200 120") == "OK neck"
    _wait_status(idle_board, "idle", "90,90,90,90,90,90,120")
    widths = _median_widths(idle_board)
    for joint, angle in enumerate([90, 90, 90, 90, 90, 90, 120]):
        assert abs(widths[joint] - expected_pulse_us(joint, angle)) <= TOLERANCE_US, (joint, widths)
    assert "attached=1" in idle_board.link.command("STATUS"), "a neck held away from rest stays attached"


def test_neck_keeps_a_held_pose_and_is_clamped_to_the_neck_limit(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("POSE 0 90 90 90 90 30 150 90") == "OK pose"
    link.wait_for("DONE pose", REST_WAIT_S)
    assert link.command("NECK 0 10") == "OK neck"
    _wait_status(idle_board, "idle", "90,90,90,90,30,150,45")


def test_a_neck_replaces_a_neck_and_reports_its_state_while_moving(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("NECK 3000 130") == "OK neck"
    assert STATUS_RE.match(link.command("STATUS")).group(1) == "neck"  # type: ignore[union-attr]
    assert link.command("NECK 0 60") == "OK neck"
    _wait_status(idle_board, "idle", "90,90,90,90,90,90,60")


def test_a_gesture_owns_the_neck_and_takes_over_a_neck_move(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("NECK 2000 130") == "OK neck"
    assert link.command("PLAY happy 1").startswith("OK play happy 1 ")
    assert link.command("NECK 0 100") == "BUSY"
    link.wait_for("DONE happy", 20.0)
    assert link.command("NECK 0 100") == "OK neck"
    _wait_status(idle_board, "idle", "90,90,90,90,90,90,100")


@pytest.mark.parametrize(("line", "reply"), [
    ("NECK", "ERR need 2 numbers"),
    ("NECK 100", "ERR need 2 numbers"),
    ("NECK 100 90 90", "ERR need 2 numbers"),
    ("NECK 100 x", "ERR bad number"),
    ("NECK 100 181", "ERR bad angle"),
    ("NECK 100 -1", "ERR bad angle"),
    ("NECK 10001 90", "ERR bad ms"),
    ("NECK -5 90", "ERR bad ms"),
])
def test_bad_neck_lines_are_refused_and_change_nothing(idle_board: Board, line: str, reply: str) -> None:
    assert idle_board.link.command(line) == reply
    assert STATUS_RE.match(idle_board.link.command("STATUS")).group(2) == "90,90,90,90,90,90,90"  # type: ignore[union-attr]
