"""What a gesture file says, parsed: poses, Otto-style oscillators, and the randomization bounds."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Oscillator:
    """One joint's sine: offset + amplitude * sin(phase + 2 pi t / period), degrees."""

    amplitude_deg: float
    offset_deg: float
    phase_deg: float


@dataclass(frozen=True)
class Move:
    """A pose to reach over ms, or oscillators run for cycles of period_ms."""

    ms: int = 0
    to: dict[str, float] | None = None
    oscillate: dict[str, Oscillator] | None = None
    period_ms: int = 0
    cycles: tuple[int, int] = (1, 1)
    steps_per_cycle: int = 8


@dataclass(frozen=True)
class Bounds:
    """How much a play may vary: amplitude and timing factors, and whether it may mirror."""

    amplitude: tuple[float, float] = (1.0, 1.0)
    timing: tuple[float, float] = (1.0, 1.0)
    mirror: bool = False
