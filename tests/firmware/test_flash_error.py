"""avrdude's failure is reported by its error line, not by its closing courtesy line."""

from __future__ import annotations

from botson.firmware.flash import avrdude_error

NOT_A_PORT = """avrdude OS error: cannot set attributes for port /dev/null: Inappropriate ioctl for device
avrdude error: unable to open programmer arduino on port /dev/null

avrdude done.  Thank you.
"""


def test_the_error_line_is_reported_not_thank_you() -> None:
    assert avrdude_error(NOT_A_PORT) == "avrdude error: unable to open programmer arduino on port /dev/null"


def test_old_avrdude_without_the_word_error_gives_its_last_real_line() -> None:
    out = "avrdude: stk500_recv(): programmer is not responding\n\navrdude done.  Thank you.\n"
    assert avrdude_error(out) == "avrdude: stk500_recv(): programmer is not responding"


def test_no_output() -> None:
    assert avrdude_error("") == "no output"
