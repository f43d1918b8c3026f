"""What the board's lines mean (docs/protocol.md): its banner, a STATUS reply's angles, which reply answers which command."""

from __future__ import annotations

import re

BANNER = re.compile(r"^(READY|VERSION) botson-fw (\S+) proto=(\d+)")
"""The ready banner (or the VERSION reply, for a board that didn't reset)."""

STATUS_ANGLES = re.compile(r"\bangles=(-?\d+(?:,-?\d+){6})\b")
"""The angles field of a STATUS reply."""

ASYNC_PREFIXES = ("DONE", "READY", "ERR watchdog")
"""Lines the board sends on its own, not as the reply to a command."""

REPORTS = ("STATUS", "VERSION", "TRIMS")
"""Commands answered by a line starting with their own name."""


def parse_angles(reply: str | None) -> tuple[int, ...] | None:
    """The 7 angles of a STATUS reply, or None if it isn't one."""
    match = STATUS_ANGLES.search(reply or "")
    return tuple(int(a) for a in match.group(1).split(",")) if match else None


def reply_fits(command: str, reply: str) -> bool:
    """Whether a reply can be the answer to a command (protocol v1's reply forms)."""
    verb = command.split()[0] if command.split() else ""
    if reply.startswith("ERR"):
        return True
    if verb in REPORTS:
        return reply.startswith(verb)
    if reply == "BUSY":
        return True
    word = "play" if verb in ("a", "b", "c", "d", "e") else verb.lower()
    return reply == f"OK {word}" or reply.startswith(f"OK {word} ")
