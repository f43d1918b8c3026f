"""Head tracking: from the followed person's face to a neck angle, smoothly, with a dead band and no hunting.

The person followed is the same from frame to frame (botson/eyes/follow.py): the
nearest face when nobody is followed yet, then whoever is where they were.

The bearing of the face (degrees, neck frame: 90 ahead, above 90 towards the robot's
right arm) is smoothed with a time constant; the neck starts moving only when the
smoothed bearing leaves the dead band around it, then follows within a speed limit
until it is within settle_deg, and stops (hysteresis: small jitter never restarts it);
for pursuit_s after a move it keeps following smaller errors, so a slowly moving face
is followed smoothly rather than in steps.
With nobody seen for lost_s it goes back to centre. Paused while a gesture owns the neck.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from botson.eyes.faces import Face
from botson.eyes.follow import PersonLock

CENTRE_DEG = 90.0
NECK_LIMITS_DEG = (45.0, 135.0)
"""The neck's joint limit (docs/protocol.md)."""


@dataclass(frozen=True)
class TrackSettings:
    """How the neck follows a face."""

    fov_deg: float = 62.0
    """Horizontal field of view of the camera."""
    mount: str = "head"
    """'head': the camera turns with the neck; 'body': it is fixed, looking ahead."""
    dead_band_deg: float = 5.0
    """The neck stays put while the face is within this of where it looks."""
    settle_deg: float = 1.5
    """A move ends once the neck is this close to the smoothed bearing."""
    max_speed_deg_s: float = 120.0
    """Well under the firmware's 300 deg/s."""
    smoothing_s: float = 0.15
    """Time constant of the bearing's exponential smoothing."""
    lost_s: float = 3.0
    """Nobody seen this long: back to centre."""
    pursuit_s: float = 0.5
    """For this long after a move the neck follows errors above settle_deg (a face moving slowly is
    pursued smoothly, not in dead-band steps); after it, only errors beyond the dead band move it."""


class NeckTracker:
    """Turns per-frame faces into neck angles; step() says where to send the neck, or None to hold."""

    def __init__(self, settings: TrackSettings | None = None) -> None:
        self.settings = settings or TrackSettings()
        self.neck_deg = CENTRE_DEG
        """Where the neck was last sent."""
        self.paused = False
        self.lock = PersonLock()
        """Who is followed: the same person from frame to frame."""
        self._smoothed: float | None = None
        self._moving = False
        self._last_t_s: float | None = None
        self._last_seen_s: float | None = None
        self._moved_at_s = -1e9

    def bearing_deg(self, face: Face, neck_at_frame_deg: float) -> float:
        """The face's direction in the neck's frame of reference."""
        offset = (face.x - 0.5) * self.settings.fov_deg
        base = neck_at_frame_deg if self.settings.mount == "head" else CENTRE_DEG
        return base + offset

    def follow(self, t_s: float, faces: list[Face]) -> Face | None:
        """The face of the person being followed in this frame (the same person across frames: PersonLock)."""
        return self.lock.pick(t_s, faces, lambda face: self.bearing_deg(face, self.neck_deg))

    def pause(self) -> None:
        """A gesture uses the neck: hold off."""
        self.paused = True

    def resume(self, neck_deg: float = CENTRE_DEG) -> None:
        """The gesture is over and left the neck at neck_deg (rest: 90)."""
        self.paused, self.neck_deg, self._moving = False, neck_deg, False
        self._smoothed, self._last_t_s = None, None

    def step(self, t_s: float, faces: list[Face]) -> float | None:
        """One frame at time t_s: the new neck angle to send, or None to hold where it is."""
        dt_s = 0.0 if self._last_t_s is None else max(0.0, t_s - self._last_t_s)
        self._last_t_s = t_s
        person = self.follow(t_s, faces)
        if self.paused:
            return None
        goal = self._goal(t_s, dt_s, person)
        if goal is None:
            return None
        return self._move_towards(goal, t_s, dt_s)

    def _goal(self, t_s: float, dt_s: float, face: Face | None) -> float | None:
        """Where the neck should end up: the smoothed face bearing, centre when nobody is there, None to hold."""
        if face is None:
            if self._last_seen_s is not None and t_s - self._last_seen_s < self.settings.lost_s:
                return None
            self._smoothed = None
            return CENTRE_DEG
        self._last_seen_s = t_s
        bearing = self.bearing_deg(face, self.neck_deg)
        if self._smoothed is None or dt_s <= 0:
            self._smoothed = bearing
        else:
            self._smoothed += (1 - math.exp(-dt_s / self.settings.smoothing_s)) * (bearing - self._smoothed)
        return self._smoothed

    def _move_towards(self, goal: float, t_s: float, dt_s: float) -> float | None:
        """Dead band to start (settle_deg while pursuing), settle_deg to stop, the speed limit in between."""
        low, high = NECK_LIMITS_DEG
        goal = min(high, max(low, goal))
        error = goal - self.neck_deg
        pursuing = t_s - self._moved_at_s <= self.settings.pursuit_s
        start_deg = self.settings.settle_deg if pursuing else self.settings.dead_band_deg
        if not self._moving and abs(error) < start_deg:
            return None
        self._moving = abs(error) > self.settings.settle_deg
        limit = self.settings.max_speed_deg_s * (dt_s if dt_s > 0 else 0.1)
        step = max(-limit, min(limit, error))
        if abs(step) < 0.5:
            return None
        self.neck_deg += step
        self._moved_at_s = t_s
        return self.neck_deg
