"""Gesture files: moves (poses and Otto-style oscillators) expanded into seeded keyframes.

A gesture is one JSON file in botson/body/gestures/. Its moves are either a
pose (`to` some angles over `ms`) or an oscillation (per joint: amplitude,
offset, phase, as Otto DIY defines its moves, sampled into keyframes). Each
play draws an amplitude factor, a timing factor, a cycle count and a side
(mirror) from the file's bounds with a seeded RNG, so a seed reproduces a play.
The drawing and the expansion are botson/body/table.py, the same integer
algorithm the firmware runs on the same tables (firmware/gestures.h is
generated from these files), so a seed plays the same on every body.
Files are validated against the joint limits at the largest amplitude before
anything is sent.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from botson.body.moves import Bounds, Move, Oscillator
from botson.body.table import SEED_MODULUS, Choice, Table, compile_table, draw
from botson.body.table import expand as expand_table
from botson.errors import BotsonError

GESTURE_DIR = Path(__file__).parent / "gestures"
"""Where the bundled gesture files live."""

BUILT_IN = ("greeting", "happy", "sad", "serious", "dance")
"""The paper's five gestures, in letter order a..e (the firmware has them built in too)."""

__all__ = ["BUILT_IN", "GESTURE_DIR", "Bounds", "Choice", "Gesture", "GestureError", "Keyframe", "Move",
           "Oscillator", "duration_ms", "expand"]


class GestureError(BotsonError):
    """A gesture file is unreadable or would break a joint limit; names the file and the joint."""


@dataclass(frozen=True)
class Keyframe:
    """Move every joint to `angles` (degrees, firmware order) over `ms` milliseconds."""

    ms: int
    angles: tuple[int, ...]


@dataclass(frozen=True)
class Gesture:
    """A named gesture loaded from its file."""

    name: str
    letter: str
    about: str
    moves: tuple[Move, ...]
    bounds: Bounds
    path: Path

    @cached_property
    def table(self) -> Table:
        """The gesture compiled to the firmware's integer table (what gestures.h holds)."""
        return compile_table(self.moves, self.bounds)

    def choose(self, seed: int | None) -> Choice:
        """Draw this play's randomization from the bounds (seed None: a random 16-bit seed)."""
        return draw(self.table, random.randrange(SEED_MODULUS) if seed is None else seed)

    def keyframes(self, seed: int | None = None) -> list[Keyframe]:
        """The keyframes of one play, from rest back to rest; same seed, same frames (here and on the board)."""
        return expand(self, self.choose(seed))

    def extreme_keyframes(self) -> list[Keyframe]:
        """The frames at the largest amplitude and most cycles (what validation checks)."""
        cycles = tuple(move.cycles[1] for move in self.moves)
        choice = Choice(self.table.amplitude_pct[1], self.table.timing_pct[0], False, cycles)
        return expand(self, choice)


def duration_ms(frames: list[Keyframe]) -> int:
    """How long a list of keyframes takes to play, milliseconds."""
    return sum(frame.ms for frame in frames)


def expand(gesture: Gesture, choice: Choice) -> list[Keyframe]:
    """Keyframes of one play: scaled around rest, mirrored, retimed, speed-limited (botson/body/table.py)."""
    return [Keyframe(ms, angles) for ms, angles in expand_table(gesture.table, choice)]
