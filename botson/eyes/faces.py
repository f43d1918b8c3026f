"""A face found in a frame, in fractions of the frame, and the words the text model gets about them."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Face:
    """One detected face: centre and box size as fractions (0..1) of the frame's width and height."""

    x: float
    """Centre, fraction of the width from the left edge of the image."""
    y: float
    """Centre, fraction of the height from the top."""
    w: float
    """Box width, fraction of the frame's width."""
    h: float
    """Box height, fraction of the frame's height."""
    score: float
    """The detector's confidence, 0..1."""

    @property
    def area(self) -> float:
        """Box area as a fraction of the frame (the nearest person has the largest face)."""
        return self.w * self.h

    def rounded(self) -> dict[str, float]:
        """The face as JSON-ready numbers, 3 decimals."""
        return {key: round(value, 3) for key, value in asdict(self).items()}


def nearest(faces: list[Face]) -> Face | None:
    """The face of the person in front: the largest box."""
    return max(faces, key=lambda f: f.area) if faces else None


def side_words(face: Face) -> str:
    """Where a face is, seen from the robot (the camera's left is the robot's left)."""
    if face.x < 0.4:
        return "to your left"
    if face.x > 0.6:
        return "to your right"
    return "straight ahead"


COUNT_WORDS = {1: "one person", 2: "two people", 3: "three people"}


def describe(faces: list[Face]) -> str:
    """One short line for a text-only model: 'one person in front of you, to your left'."""
    if not faces:
        return "nobody is in front of you"
    who = COUNT_WORDS.get(len(faces), f"{len(faces)} people")
    face = nearest(faces)
    assert face is not None
    closest = ", the nearest" if len(faces) > 1 else ""
    return f"{who} in front of you{closest} {side_words(face)}"
