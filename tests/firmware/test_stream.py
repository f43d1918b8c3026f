"""Keyframe streams in the real firmware: queueing, BUSY when full, DONE stream, the watchdog."""

from __future__ import annotations

import time

from .helpers import REST_WAIT_S, Board


def test_stream_plays_queued_frames_and_reports_done(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("KF 200 90 90 90 90 60 120 90") == "OK kf"
    assert link.command("KF 200 90 90 90 90 120 60 90") == "OK kf"
    assert link.command("KF 200 90 90 90 90 90 90 90") == "OK kf"
    assert "state=stream" in link.command("STATUS")
    assert link.command("KF END") == "OK kf end"
    assert link.wait_for("DONE ", REST_WAIT_S) == "DONE stream"
    assert "state=idle angles=90,90,90,90,90,90,90" in link.command("STATUS")


def test_a_full_queue_answers_busy(idle_board: Board) -> None:
    link = idle_board.link
    replies = [link.command("KF 1000 90 90 90 90 100 80 90") for _ in range(12)]
    assert replies[:9] == ["OK kf"] * 9  # one playing + 8 waiting
    assert replies[9:] == ["BUSY"] * 3
    assert link.command("REST") == "OK rest"


def test_watchdog_returns_to_rest_when_the_stream_stalls(idle_board: Board) -> None:
    link = idle_board.link
    assert link.command("KF 300 90 90 90 90 40 140 90") == "OK kf"
    last_kf_s = time.monotonic()  # before sending: the board can't have it earlier (a late OK would shorten the gap)
    assert link.command("KF 300 90 90 90 90 140 40 90") == "OK kf"
    assert link.wait_for("ERR watchdog", REST_WAIT_S) == "ERR watchdog"
    # 500 ms of simulated time; a simulator catching up after a stall runs faster than the wall
    # clock (CI saw 0.41 s), so the wall-clock bound only rules out a watchdog that fires at once.
    assert time.monotonic() - last_kf_s >= 0.2, "the watchdog fired long before 500 ms"
    assert link.wait_for("DONE ", REST_WAIT_S) == "DONE rest"
    assert "state=idle angles=90,90,90,90,90,90,90" in link.command("STATUS")
