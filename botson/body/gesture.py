"""Gesture files: moves (poses and Otto-style oscillators) expanded into seeded keyframes.

A gesture is one JSON file in botson/body/gestures/. Its moves are either a
pose (`to` some angles over `ms`) or an oscillation (per joint: amplitude,
offset, phase, as Otto DIY defines its moves, sampled into keyframes). Each
play draws an amplitude factor, a timing factor, a cycle count and a side
(mirror) from the file's bounds with a seeded RNG, so a seed reproduces a play.
Files are validated against the joint limits at the largest amplitude before
anything is sent.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from pathlib import Path

from botson.body.base import JOINTS
from botson.body.joints import MAX_SPEED_DEG_S, REST_ANGLES, mirror_angles
from botson.errors import BotsonError

GESTURE_DIR = Path(__file__).parent / "gestures"
"""Where the bundled gesture files live."""

BUILT_IN = ("greeting", "happy", "sad", "serious", "dance")
"""The paper's five gestures, in letter order a..e (the firmware has them built in too)."""

Angles = tuple[float, ...]


class GestureError(BotsonError):
    """A gesture file is unreadable or would break a joint limit; names the file and the joint."""


@dataclass(frozen=True)
class Keyframe:
    """Move every joint to `angles` (degrees, firmware order) over `ms` milliseconds."""

    ms: int
    angles: tuple[int, ...]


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


@dataclass(frozen=True)
class Choice:
    """What one seeded play drew from the bounds."""

    amplitude: float
    timing: float
    mirrored: bool
    cycles: tuple[int, ...]


@dataclass(frozen=True)
class Gesture:
    """A named gesture loaded from its file."""

    name: str
    letter: str
    about: str
    moves: tuple[Move, ...]
    bounds: Bounds
    path: Path

    def choose(self, seed: int | None) -> Choice:
        """Draw this play's randomization from the bounds (seed None: random)."""
        rng = random.Random(seed)
        amplitude = rng.uniform(*self.bounds.amplitude)
        timing = rng.uniform(*self.bounds.timing)
        mirrored = self.bounds.mirror and rng.random() < 0.5
        cycles = tuple(rng.randint(*move.cycles) for move in self.moves)
        return Choice(amplitude, timing, mirrored, cycles)

    def keyframes(self, seed: int | None = None) -> list[Keyframe]:
        """The keyframes of one play, from rest back to rest; same seed, same frames."""
        return expand(self, self.choose(seed))

    def extreme_keyframes(self) -> list[Keyframe]:
        """The frames at the largest amplitude and most cycles (what validation checks)."""
        cycles = tuple(move.cycles[1] for move in self.moves)
        choice = Choice(self.bounds.amplitude[1], self.bounds.timing[0], False, cycles)
        return expand(self, choice)


def duration_ms(frames: list[Keyframe]) -> int:
    """How long a list of keyframes takes to play, milliseconds."""
    return sum(frame.ms for frame in frames)


def _nominal_frames(gesture: Gesture, choice: Choice) -> list[tuple[float, Angles]]:
    """(ms, angles) at nominal amplitude and timing, before mirroring; starts after rest."""
    frames: list[tuple[float, Angles]] = []
    pose: Angles = tuple(float(a) for a in REST_ANGLES)
    for move, cycles in zip(gesture.moves, choice.cycles, strict=True):
        if move.to is not None:
            pose = tuple(float(move.to.get(joint, pose[i])) for i, joint in enumerate(JOINTS))
            frames.append((float(move.ms), pose))
        else:
            frames.extend(_oscillation(move, cycles, pose))
            pose = frames[-1][1]
    return frames


def _oscillation(move: Move, cycles: int, pose: Angles) -> list[tuple[float, Angles]]:
    """Keyframes sampled from a move's oscillators; joints without one hold their pose."""
    oscillators = move.oscillate or {}
    step_ms = move.period_ms / move.steps_per_cycle
    frames = []
    for step in range(cycles * move.steps_per_cycle + 1):
        t = step / move.steps_per_cycle * 2 * math.pi
        angles = tuple(
            _oscillator_at(oscillators[joint], t) if joint in oscillators else pose[i]
            for i, joint in enumerate(JOINTS)
        )
        frames.append((step_ms, angles))
    return frames


def _oscillator_at(osc: Oscillator, t_rad: float) -> float:
    """One oscillator's angle at phase t, degrees."""
    return osc.offset_deg + osc.amplitude_deg * math.sin(math.radians(osc.phase_deg) + t_rad)


def _slowest_ms(before: tuple[int, ...], after: tuple[int, ...], ms: float) -> int:
    """ms, lengthened if needed so no joint beats the speed limit (so the table is honest)."""
    largest_deg = max(abs(a - b) for a, b in zip(before, after, strict=True))
    return max(round(ms), math.ceil(largest_deg / MAX_SPEED_DEG_S * 1000))


def expand(gesture: Gesture, choice: Choice) -> list[Keyframe]:
    """Keyframes of one play: scaled around rest, mirrored, retimed, speed-limited."""
    frames = [Keyframe(0, REST_ANGLES)]
    for ms, nominal in _nominal_frames(gesture, choice):
        scaled = tuple(90 + (a - 90) * choice.amplitude for a in nominal)
        if choice.mirrored:
            scaled = mirror_angles(scaled)
        angles = tuple(round(a) for a in scaled)
        frames.append(Keyframe(_slowest_ms(frames[-1].angles, angles, ms * choice.timing), angles))
    return frames
