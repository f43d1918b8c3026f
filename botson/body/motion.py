"""Firmware motion semantics on the host: clamp every target, limit speed, interpolate by time.

The simulated body plays keyframes through this so it moves exactly as the
firmware would: a keyframe that asks for more than MAX_SPEED_DEG_S takes longer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from botson.body.gesture import Keyframe
from botson.body.joints import MAX_SPEED_DEG_S, clamp_angles


@dataclass(frozen=True)
class Segment:
    """A straight move from start to end angles (degrees) over duration_s seconds."""

    start: tuple[float, ...]
    end: tuple[float, ...]
    duration_s: float

    def at(self, t_s: float) -> tuple[float, ...]:
        """The pose t_s seconds into the segment (held at the end after it)."""
        if self.duration_s <= 0 or t_s >= self.duration_s:
            return self.end
        f = max(t_s, 0.0) / self.duration_s
        return tuple(a + (b - a) * f for a, b in zip(self.start, self.end, strict=True))


def segment_to(start: Sequence[float], target: Sequence[float], ms: float) -> Segment:
    """The segment the firmware would play for one target: clamped, and no faster than the speed limit."""
    end = clamp_angles(target)
    largest_deg = max(abs(a - b) for a, b in zip(start, end, strict=True))
    duration_s = max(ms / 1000, largest_deg / MAX_SPEED_DEG_S)
    return Segment(tuple(start), end, duration_s)


def plan(start: Sequence[float], frames: Sequence[Keyframe]) -> list[Segment]:
    """Segments for a list of keyframes, each starting where the last one ended."""
    segments: list[Segment] = []
    pose = tuple(float(a) for a in start)
    for frame in frames:
        segment = segment_to(pose, frame.angles, frame.ms)
        segments.append(segment)
        pose = segment.end
    return segments


def total_s(segments: Sequence[Segment]) -> float:
    """How long a plan takes, seconds."""
    return math.fsum(s.duration_s for s in segments)


def pose_at(segments: Sequence[Segment], t_s: float) -> tuple[float, ...]:
    """Where a plan has the joints t_s seconds after its start (the last pose after its end)."""
    for segment in segments:
        if t_s < segment.duration_s:
            return segment.at(t_s)
        t_s -= segment.duration_s
    return segments[-1].end
