"""Keep following the same person from frame to frame, not whoever's face is largest in each frame.

The person being followed is the face whose bearing (degrees, the neck's frame)
is nearest to where they were last seen, within gate_deg plus the distance they
could walk since (a person at 1.5 m covers about 40 deg/s at a brisk walk; at
most WALK_GAP_S of walking, so a missed detection doesn't hand them over to
whoever stands a step away).
Someone else stepping in, even nearer the robot, doesn't take the robot's
attention; when the followed person hasn't been seen for keep_s (they left,
or were hidden), the nearest face (the largest) is followed instead. If they
were alone, a face elsewhere is taken at once (a jump, or the only person).
"""

from __future__ import annotations

from collections.abc import Callable

from botson.eyes.faces import Face, nearest

GATE_DEG = 8.0
"""A face within this of the followed person's last bearing is them (plus what they could have walked)."""
WALK_DEG_S = 40.0
"""How fast a person may move across the robot's view, degrees per second."""
WALK_GAP_S = 0.25
"""The walking allowance stops growing after this long unseen (someone else a step away isn't them)."""
KEEP_S = 1.0
"""The followed person unseen this long: follow the nearest face instead."""


class PersonLock:
    """Picks, each frame, the face of the person being followed."""

    def __init__(self, gate_deg: float = GATE_DEG, walk_deg_s: float = WALK_DEG_S, keep_s: float = KEEP_S) -> None:
        self.gate_deg, self.walk_deg_s, self.keep_s = gate_deg, walk_deg_s, keep_s
        self.person: Face | None = None
        """The followed person's face when last seen (None: nobody followed)."""
        self.switches = 0
        """How many times a new person was taken on (the first included)."""
        self._bearing_deg = 0.0
        self._seen_s = 0.0
        self._others_beside = 0
        """Other faces in the last frame the followed person was in (0: they were alone)."""

    def pick(self, t_s: float, faces: list[Face], bearing_of: Callable[[Face], float]) -> Face | None:
        """This frame's face of the followed person; None when they aren't in it."""
        if self.person is not None and t_s - self._seen_s > self.keep_s:
            self.person = None  # gone for good: anyone may be followed now
        same = self._same_person(t_s, faces, bearing_of) if self.person is not None else None
        chosen = same
        if chosen is None and (self.person is None or not self._others_beside):
            chosen = nearest(faces)  # nobody followed yet, or nobody else was there: a face elsewhere is a new start
        if chosen is not None:
            if same is None:
                self.switches += 1
            self.person, self._bearing_deg, self._seen_s = chosen, bearing_of(chosen), t_s
            self._others_beside = len(faces) - 1
        return chosen

    def _same_person(self, t_s: float, faces: list[Face], bearing_of: Callable[[Face], float]) -> Face | None:
        """The face nearest the followed person's last bearing, if it is close enough to be them."""
        reach_deg = self.gate_deg + self.walk_deg_s * min(t_s - self._seen_s, WALK_GAP_S)
        distances = [(abs(bearing_of(face) - self._bearing_deg), face) for face in faces]
        close = [(distance, face) for distance, face in distances if distance <= reach_deg]
        return min(close, key=lambda pair: pair[0])[1] if close else None
