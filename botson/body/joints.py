"""Joint limits and speed limit: the same numbers as the firmware header (docs/protocol.md).

Every pose the host sends or simulates is checked or clamped against this
table, so a gesture file can never ask a servo to break the robot.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from botson.body.base import JOINTS

REST_ANGLES: tuple[int, ...] = (90,) * len(JOINTS)
"""Rest pose in firmware joint order: every servo centred."""

LIMITS_DEG: dict[str, tuple[int, int]] = {
    "left_foot": (60, 120),
    "right_foot": (60, 120),
    "left_leg": (50, 130),
    "right_leg": (50, 130),
    "left_arm": (0, 180),
    "right_arm": (0, 180),
    "neck": (45, 135),
}
"""Lowest and highest angle per joint, degrees (the firmware clamps every target to these)."""

MAX_SPEED_DEG_S = 300.0
"""Fastest any joint may move, degrees per second (the firmware limits every step)."""

MIRROR_PAIRS = (("left_foot", "right_foot"), ("left_leg", "right_leg"), ("left_arm", "right_arm"))
"""Left/right joints swapped when a gesture is mirrored (e.g. wave with the other arm)."""


def clamp_angles(angles: Sequence[float]) -> tuple[float, ...]:
    """Angles (firmware order) clamped to each joint's limits, as the firmware does."""
    return tuple(
        min(max(angle, LIMITS_DEG[joint][0]), LIMITS_DEG[joint][1])
        for joint, angle in zip(JOINTS, angles, strict=True)
    )


def out_of_limits(angles: Sequence[float]) -> str | None:
    """The first joint whose angle is outside its limits, described; None if all are inside."""
    for joint, angle in zip(JOINTS, angles, strict=True):
        low, high = LIMITS_DEG[joint]
        if not low <= angle <= high:
            return f"{joint} = {angle:g} deg is outside {low}..{high}"
    return None


def mirror_angles(angles: Sequence[float]) -> tuple[float, ...]:
    """The mirror image of a pose: left and right swapped, and every deviation from 90 negated.

    Otto-style bodies mount left and right servos facing each other, so the
    mirror of "left arm up at 170" is "right arm up at 10".
    """
    by_joint = dict(zip(JOINTS, angles, strict=True))
    mirrored = {joint: 180.0 - angle for joint, angle in by_joint.items()}
    for left, right in MIRROR_PAIRS:
        mirrored[left], mirrored[right] = mirrored[right], mirrored[left]
    return tuple(mirrored[joint] for joint in JOINTS)


def as_dict(angles: Sequence[float]) -> dict[str, float]:
    """A pose in firmware order as {joint: degrees} (for PoseSent)."""
    return {joint: float(angle) for joint, angle in zip(JOINTS, angles, strict=True)}


def from_dict(pose: Mapping[str, float], base: Sequence[float] = REST_ANGLES) -> tuple[float, ...]:
    """A {joint: degrees} mapping as a tuple in firmware order; missing joints take base."""
    return tuple(float(pose.get(joint, base[i])) for i, joint in enumerate(JOINTS))
