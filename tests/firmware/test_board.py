"""The same protocol checks against a real, flashed Uno/Nano (skipped without one)."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from botson.firmware.link import LineLink

PORT_ENV = "BOTSON_BOARD_PORT"


@pytest.fixture()
def board_link() -> Iterator[LineLink]:
    """A link to the board on $BOTSON_BOARD_PORT (flashed with `botson firmware flash`)."""
    port = os.environ.get(PORT_ENV)
    if not port:
        pytest.skip(f"no board: flash one with `botson firmware flash --port P` and set {PORT_ENV}=P")
    link = LineLink(port)
    yield link
    link.close()


@pytest.mark.hardware
def test_real_board_greets_plays_and_rests(board_link: LineLink) -> None:
    assert board_link.wait_banner(10.0).startswith("READY botson-fw")  # the board resets on open
    assert board_link.command("VERSION").startswith("VERSION botson-fw ")
    assert board_link.command("PLAY greeting 1").startswith("OK play greeting 1 ")
    assert board_link.wait_for("DONE ", 10.0) == "DONE greeting"
    assert "angles=90,90,90,90,90,90,90" in board_link.command("STATUS")
