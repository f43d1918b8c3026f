"""Trims in the firmware's EEPROM: applied to the pulses, saved, and still there after a reset."""

from __future__ import annotations

from pathlib import Path

from botson.firmware.pulses import expected_pulse_us

from .helpers import REST_WAIT_S, Board, require_sim, start_board


def _rest_widths(board: Board) -> list[float]:
    """Measured widths per joint once the body holds its rest pose (servos attached)."""
    assert board.link.command("POSE 0 90 90 90 90 90 91 90") == "OK pose"
    board.link.wait_for("DONE pose", REST_WAIT_S)
    frame = board.frames_after_now(count=2)[-1]
    return [w for w in frame.us if w is not None]


def test_saved_trims_survive_a_reset_and_unsaved_ones_do_not(tmp_path: Path) -> None:
    require_sim()
    eeprom = tmp_path / "eeprom.bin"
    sim, link, banner = start_board(eeprom)
    try:
        assert link.command("TRIMS") == "TRIMS 0,0,0,0,0,0,0"
        assert link.command("TRIM 0 10") == "OK trim"
        assert link.command("TRIM 6 -20") == "OK trim"
        assert link.command("SAVE") == "OK save"
        assert link.command("TRIM 1 5") == "OK trim"  # never saved
        assert link.command("TRIMS") == "TRIMS 10,5,0,0,0,0,-20"
    finally:
        link.close()
        sim.stop()
    sim, link, banner = start_board(eeprom)
    try:
        assert banner.startswith("READY botson-fw")
        assert link.command("TRIMS") == "TRIMS 10,0,0,0,0,0,-20"
        widths = _rest_widths(Board(sim, link, banner))
        assert abs(widths[0] - expected_pulse_us(0, 90, 10)) <= 12
        assert abs(widths[6] - expected_pulse_us(6, 90, -20)) <= 12
        assert abs(widths[1] - expected_pulse_us(1, 90)) <= 12
    finally:
        link.close()
        sim.__exit__(None, None, None)
