"""Which turn-taking a robot gets from config: full duplex only where the mic cannot hear the robot."""

from __future__ import annotations

import sys
from typing import Any

from botson.config import Config
from botson.conversation.turns.base import TurnTaking
from botson.conversation.turns.full_duplex import FullDuplex
from botson.conversation.turns.half_duplex import SEQUENTIAL_PROFILES, HalfDuplex
from botson.profile import Profile

FALLBACK_NOTE = ("ears.duplex = \"full\": the mic is not echo-free (set ears.echo_cancel, or use a "
                 "system echo canceller), so Botson mutes it while speaking (half duplex)")


def turn_taking_for(config: Config, profile: Profile, source: Any) -> type[HalfDuplex]:
    """FullDuplex when asked for (or 'auto') and the mic is echo-free; else the paper's HalfDuplex."""
    wanted = config.ears.duplex
    if wanted == "half" or source is None:
        return HalfDuplex
    echo_free = bool(getattr(source, "echo_free", False))
    if wanted == "auto":
        return FullDuplex if echo_free and profile.name not in SEQUENTIAL_PROFILES else HalfDuplex
    if not echo_free:
        print(f"botson: {FALLBACK_NOTE}", file=sys.stderr)
        return HalfDuplex
    return FullDuplex


__all__ = ["TurnTaking", "turn_taking_for"]
