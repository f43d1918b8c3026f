"""Helpers for the firmware tests: start the real firmware in simavr and talk to it."""

from __future__ import annotations

import pytest

from botson.firmware.build import missing_sim_tools
from botson.firmware.link import LineLink
from botson.firmware.sim import FirmwareSim, PulseFrame

REST_WAIT_S = 10.0
"""Generous: the simulation runs at real time at best, slower on a loaded machine."""


def require_sim() -> None:
    """Skip when the AVR toolchain or simavr is not installed."""
    missing = missing_sim_tools()
    if missing:
        pytest.skip(f"firmware simulator needs: apt-get install {' '.join(missing)}")


def is_moving(frame: PulseFrame, beyond_us: float = 3.0) -> bool:
    """True when some joint's pulse is more than beyond_us away from the 1500 us rest."""
    return any(u is not None and abs(u - 1500) > beyond_us for u in frame.us)


CLEARLY_MOVING_US = 2000 / 180
"""One degree: a play is surely under way. A pulse at rest reads up to ~5.6 us long when a serial
byte's interrupt lands on its edge (the command that starts a play arrives just before it), so a
frame 3 us from rest may not be motion yet."""


FRAME_GAP_MS = 30.0
"""Longer than a 20 ms servo frame: between two frames that far apart the servos were detached."""


def since_attached(frames: list[PulseFrame]) -> list[PulseFrame]:
    """The frames from the first whole one after the servos last attached before the motion.

    Idle at rest the board detaches its servos (docs/protocol.md); when a command attaches them
    again, the harness closes the frame left open at the detach, so that frame is stamped before
    the gap, or misses the joints that had not pulsed yet. Neither is a measurement of the play."""
    first_moving = next((i for i, frame in enumerate(frames) if is_moving(frame)), len(frames))
    start = 0
    for i in range(1, min(first_moving + 2, len(frames))):
        gap = frames[i].t_ms - frames[i - 1].t_ms > FRAME_GAP_MS
        if gap or any(u is None for u in frames[i - 1].us):
            start = i
    return frames[start:]


class Board:
    """The simulated board with its link: verbs the tests use."""

    def __init__(self, sim: FirmwareSim, link: LineLink, banner: str) -> None:
        self.sim = sim
        self.link = link
        self.banner = banner

    def settle(self) -> None:
        """Back to idle at rest, with no stale events."""
        assert self.link.command("STOP") == "OK stop"
        assert self.link.command("REST") == "OK rest"
        self.link.wait_for("DONE rest", REST_WAIT_S)
        self.link.events.clear()
        self.wait_pulses_at_rest()

    def wait_pulses_at_rest(self, rest_frames: int = 2, timeout_s: float = REST_WAIT_S) -> None:
        """Until the pulse file's last frames show every joint at rest, so later motion is a new command's."""
        import time

        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            tail = self.sim.pulses()[-rest_frames:]
            if len(tail) == rest_frames and not any(is_moving(frame) for frame in tail):
                return
            time.sleep(0.02)
        raise AssertionError(f"the pulse file never showed {rest_frames} rest frames in {timeout_s} s")

    def frames_after_now(self, count: int = 3, timeout_s: float = 10.0) -> list[PulseFrame]:
        """The next `count` frames measured from now on (sim time only moves forward)."""
        import time

        seen = len(self.sim.pulses())
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            frames = self.sim.pulses()
            if len(frames) >= seen + count + 1:
                return frames[seen + 1 : seen + 1 + count]
            time.sleep(0.05)
        raise AssertionError(f"fewer than {count} new pulse frames in {timeout_s} s (servos detached?)")


def start_board(eeprom_path: object = None) -> tuple[FirmwareSim, LineLink, str]:
    """Build and start the firmware in simavr; open its pty and read the banner."""
    sim = FirmwareSim(eeprom_path=eeprom_path)  # type: ignore[arg-type]
    sim.start()
    link = LineLink(sim.port)
    try:
        banner = link.wait_banner(15.0)
    except Exception:
        link.close()
        sim.stop()
        raise
    return sim, link, banner
