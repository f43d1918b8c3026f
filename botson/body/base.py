"""What a body promises the turn loop: play a gesture, rest, say when it's done.

Every body (simulated, the real firmware over serial, the firmware in simavr,
none at all) has these verbs, so the turn loop can't tell them apart.
"""

from __future__ import annotations

from typing import Protocol

JOINTS = ("left_foot", "right_foot", "left_leg", "right_leg", "left_arm", "right_arm", "neck")
"""The 7 servos of the Otto-DIY-style body, in firmware order."""

REST_DEG = {joint: 90.0 for joint in JOINTS}
"""Rest pose: every servo centred."""


class Body(Protocol):
    """A body that plays named gestures; emits GestureStarted/GestureDone/PoseSent on the bus."""

    name: str

    @property
    def available(self) -> bool:
        """True while the body can take commands (a serial body may be unplugged)."""
        ...

    async def start(self) -> None:
        """Connect; never raises for a missing board (the robot goes on voice-only)."""
        ...

    async def play(self, gesture: str, seed: int | None = None, turn: int = 0) -> bool:
        """Start a gesture; returns once accepted (False if unavailable or refused)."""
        ...

    async def wait_idle(self, timeout_s: float) -> bool:
        """Wait until the gesture is done and the body is at rest; False on timeout."""
        ...

    async def rest(self) -> None:
        """Go to the rest pose."""
        ...

    async def close(self) -> None:
        """Disconnect."""
        ...
