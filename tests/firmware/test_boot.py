"""The harness holds the chip in reset until the pty is opened, so a late host still gets READY."""

from __future__ import annotations

import time

from botson.firmware.link import LineLink
from botson.firmware.sim import FirmwareSim

from .helpers import require_sim


def test_banner_reaches_a_host_that_opens_the_port_late() -> None:
    require_sim()
    with FirmwareSim() as sim:
        time.sleep(1.0)
        assert sim.running and not sim.booted
        link = LineLink(sim.port)
        try:
            assert link.wait_banner(15.0).startswith("READY botson-fw ")
            assert link.command("VERSION").startswith("VERSION botson-fw ")
        finally:
            link.close()
