"""A gesture as the firmware plays it: an integer keyframe table, its seeded draws, its expansion.

This is the one algorithm both bodies run. `compile_table` turns a gesture
file's moves into nominal keyframes (oscillators sampled `steps_per_cycle`
times a period, offsets from 90 in tenths of a degree, the cycle's frames
marked as a repeat block). `firmware/gestures.h` is generated from these tables
(botson/firmware/gestures_h.py), and firmware/player.cpp runs `draw` and
`expand` line for line in C: the same xorshift32 generator, the same integer
rounding, the same speed-limit lengthening. So a seed gives the same
keyframes on the simulated body and on the board.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from botson.body.base import JOINTS
from botson.body.joints import MIRROR_PAIRS, REST_ANGLES
from botson.body.moves import Bounds, Move, Oscillator

REST_DEG = 90
SEED_MODULUS = 65536
"""Seeds are 16 bits, as the protocol's `PLAY name seed` (0..65535)."""
WARMUP_DRAWS = 4
"""Draws thrown away after seeding, so neighbouring seeds diverge."""
GESTURE_SPEED_DEG_S = 270
"""Fastest a gesture keyframe is planned, degrees per second: 90 % of the firmware's 300 deg/s limit,
so a joint that a 5 ms tick left behind catches up within the frame instead of lagging frame after frame."""


def mirror_partners() -> tuple[int, ...]:
    """For each joint (firmware order), the index of its mirror partner (the neck is its own)."""
    partner = {joint: joint for joint in JOINTS}
    for left, right in MIRROR_PAIRS:
        partner[left], partner[right] = right, left
    return tuple(JOINTS.index(partner[joint]) for joint in JOINTS)


MIRROR_OF = mirror_partners()


def div_round(numerator: int, denominator: int) -> int:
    """numerator / denominator rounded half away from zero, in integers (as the C code does it)."""
    magnitude = (abs(numerator) + denominator // 2) // denominator
    return magnitude if numerator >= 0 else -magnitude


def round_half_away(value: float) -> int:
    """A float rounded half away from zero (Python's round() rounds half to even)."""
    return int(math.floor(abs(value) + 0.5)) * (1 if value >= 0 else -1)


class XorShift32:
    """Marsaglia's xorshift32, seeded as firmware/player.cpp seeds it; 16-bit draws."""

    def __init__(self, seed: int) -> None:
        self.state = (seed % SEED_MODULUS * 2654435761 + 0x9E3779B9) & 0xFFFFFFFF
        for _ in range(WARMUP_DRAWS):
            self.next()

    def next(self) -> int:
        """The next draw, 0..65535."""
        s = self.state
        s ^= (s << 13) & 0xFFFFFFFF
        s ^= s >> 17
        s ^= (s << 5) & 0xFFFFFFFF
        self.state = s
        return (s >> 8) & 0xFFFF

    def between(self, low: int, high: int) -> int:
        """A draw in low..high inclusive (low + next % span, as the firmware computes it)."""
        return low + self.next() % (high - low + 1)


@dataclass(frozen=True)
class TableFrame:
    """Reach these offsets from rest (tenths of a degree, firmware order) `ms` after the previous frame."""

    ms: int
    offsets_ddeg: tuple[int, ...]


@dataclass(frozen=True)
class Repeat:
    """Frames first..first+count-1 play `cycles` times (drawn per play); they come from moves[move]."""

    first: int
    count: int
    cycles: tuple[int, int]
    move: int


@dataclass(frozen=True)
class Table:
    """One gesture compiled: nominal frames, repeat blocks, and the bounds in whole percent."""

    frames: tuple[TableFrame, ...]
    repeats: tuple[Repeat, ...]
    amplitude_pct: tuple[int, int]
    timing_pct: tuple[int, int]
    mirror: bool
    move_count: int


@dataclass(frozen=True)
class Choice:
    """What one seeded play drew: amplitude and timing in percent, side, and cycles per move."""

    amplitude_pct: int
    timing_pct: int
    mirrored: bool
    cycles: tuple[int, ...]

    @property
    def amplitude(self) -> float:
        """The amplitude factor (1.0 = as the file says)."""
        return self.amplitude_pct / 100

    @property
    def timing(self) -> float:
        """The timing factor (1.0 = as the file says)."""
        return self.timing_pct / 100


def percent_range(bounds: tuple[float, float]) -> tuple[int, int]:
    """A factor range as whole percents inside it, e.g. (0.85, 1.15) -> (85, 115)."""
    return math.ceil(bounds[0] * 100 - 1e-9), math.floor(bounds[1] * 100 + 1e-9)


def _offsets_ddeg(angles: Sequence[float]) -> tuple[int, ...]:
    """Angles as offsets from rest in tenths of a degree."""
    return tuple(round_half_away((a - REST_DEG) * 10) for a in angles)


def _oscillator_at(osc: Oscillator, step: int, steps: int) -> float:
    """One oscillator's angle at sample `step` of `steps` per period, degrees."""
    return osc.offset_deg + osc.amplitude_deg * math.sin(math.radians(osc.phase_deg) + 2 * math.pi * step / steps)


def _oscillation_frames(move: Move, pose: tuple[float, ...]) -> list[tuple[int, tuple[float, ...]]]:
    """The lead-in frame (to the oscillation's start) and one cycle's frames, as (ms, angles).

    Sample k ends at round(k * period / steps) ms into the cycle, so a cycle
    lasts exactly period_ms and the cycle's frames repeat unchanged.
    """
    oscillators = move.oscillate or {}
    steps = move.steps_per_cycle

    def angles_at(step: int) -> tuple[float, ...]:
        return tuple(
            _oscillator_at(oscillators[joint], step, steps) if joint in oscillators else pose[i]
            for i, joint in enumerate(JOINTS)
        )

    def end_ms(step: int) -> int:
        return round_half_away(step * move.period_ms / steps)

    frames = [(end_ms(1), angles_at(0))]
    frames.extend((end_ms(k) - end_ms(k - 1), angles_at(k)) for k in range(1, steps + 1))
    return frames


def compile_table(moves: Sequence[Move], bounds: Bounds) -> Table:
    """A gesture's moves as the integer table the firmware holds (and the host expands the same way)."""
    frames: list[TableFrame] = []
    repeats: list[Repeat] = []
    pose: tuple[float, ...] = tuple(float(a) for a in REST_ANGLES)
    for index, move in enumerate(moves):
        if move.to is not None:
            pose = tuple(float(move.to.get(joint, pose[i])) for i, joint in enumerate(JOINTS))
            frames.append(TableFrame(move.ms, _offsets_ddeg(pose)))
            continue
        lead_in, *cycle = _oscillation_frames(move, pose)
        frames.append(TableFrame(lead_in[0], _offsets_ddeg(lead_in[1])))
        repeats.append(Repeat(len(frames), len(cycle), move.cycles, index))
        frames.extend(TableFrame(ms, _offsets_ddeg(angles)) for ms, angles in cycle)
        pose = cycle[-1][1]
    return Table(tuple(frames), tuple(repeats), percent_range(bounds.amplitude), percent_range(bounds.timing),
                 bounds.mirror, len(moves))


def draw(table: Table, seed: int) -> Choice:
    """This seed's play: amplitude %, timing %, side, then one cycle count per repeat block, in that order."""
    rng = XorShift32(seed)
    amplitude_pct = rng.between(*table.amplitude_pct)
    timing_pct = rng.between(*table.timing_pct)
    side = rng.next() & 1  # drawn even when the gesture never mirrors, as the firmware does
    mirrored = table.mirror and side == 1
    cycles = [1] * table.move_count
    for repeat in table.repeats:
        cycles[repeat.move] = rng.between(*repeat.cycles)
    return Choice(amplitude_pct, timing_pct, mirrored, tuple(cycles))


def sequence(table: Table, cycles: Sequence[int]) -> Iterator[TableFrame]:
    """The table's frames in play order, each repeat block played its drawn number of times."""
    starts = {repeat.first: repeat for repeat in table.repeats}
    index = 0
    while index < len(table.frames):
        repeat = starts.get(index)
        if repeat is None:
            yield table.frames[index]
            index += 1
            continue
        block = table.frames[repeat.first : repeat.first + repeat.count]
        for _ in range(cycles[repeat.move]):
            yield from block
        index += repeat.count


def sided_angles(frame: TableFrame, choice: Choice) -> tuple[int, ...]:
    """A frame's angles for this play: mirrored if drawn so, offsets scaled by the amplitude, whole degrees."""
    offsets = frame.offsets_ddeg
    if choice.mirrored:
        offsets = tuple(-offsets[MIRROR_OF[j]] for j in range(len(offsets)))
    return tuple(REST_DEG + div_round(o * choice.amplitude_pct, 1000) for o in offsets)


def fastest_ms(before: Sequence[int], after: Sequence[int]) -> int:
    """The shortest time a keyframe may take at GESTURE_SPEED_DEG_S, whole ms rounded up."""
    largest_deg = max(abs(a - b) for a, b in zip(before, after, strict=True))
    return (largest_deg * 1000 + GESTURE_SPEED_DEG_S - 1) // GESTURE_SPEED_DEG_S


def expand(table: Table, choice: Choice) -> list[tuple[int, tuple[int, ...]]]:
    """One play's keyframes as (ms, angles), after a (0 ms, rest) first frame.

    Time is scaled on the running total (round(total * timing % / 100)), so
    rounding never accumulates over a long oscillation; a frame too fast for
    the speed limit is lengthened (and only that frame).
    """
    frames: list[tuple[int, tuple[int, ...]]] = [(0, REST_ANGLES)]
    nominal_ms = scaled_ms = 0
    for frame in sequence(table, choice.cycles):
        nominal_ms += frame.ms
        end_ms = div_round(nominal_ms * choice.timing_pct, 100)
        angles = sided_angles(frame, choice)
        frames.append((max(end_ms - scaled_ms, fastest_ms(frames[-1][1], angles)), angles))
        scaled_ms = end_ms
    return frames
