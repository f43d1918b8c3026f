"""A synthetic video of a face moving across the frame, for the tracking measurement and tests.

`python -m botson.eyes.synthetic OUT.avi` writes it (MJPG, 15 fps, 320×240) with
OpenCV's built-in encoder; face_x_at() is the ground truth at any time.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from botson.eyes.scenes import FRAME_SIZE, background, paste

FPS = 15.0
FACE_PX = 60
PATH = ((0.0, 0.25), (1.5, 0.25), (3.5, 0.8), (6.0, 0.8), (7.0, 0.4), (9.5, 0.4), (9.51, 0.75), (11.5, 0.75))
"""(time s, face centre x): holds, moves right over 2 s, holds, moves back over 1 s, holds, jumps right
(as if someone else stepped in), holds."""

HOLDS_S = ((3.5, 6.0), (7.0, 9.5), (9.51, 11.5))
"""(stop, next move or end) of each hold after a move: where settling is measured."""


TWO_PEOPLE_S = 7.0
"""Length of the two-people video."""
NEWCOMER = (70, 0.75, 1.5)
"""The second person: face width px (nearer the robot than the first), centre x, when they step in (s)."""
FIRST = (50, ((0.0, 0.3), (2.0, 0.3), (4.0, 0.38), (5.0, 0.38)))
"""The first person: face width px, and their path (time s, centre x) until they leave at 5 s."""


def face_x_at(t_s: float) -> float:
    """Ground-truth face centre (fraction of the width) at time t_s, linear between PATH points."""
    times, xs = zip(*PATH, strict=True)
    return float(np.interp(t_s, times, xs))


def duration_s() -> float:
    """Length of the video."""
    return PATH[-1][0]


def frame_at(t_s: float, base: np.ndarray | None = None) -> np.ndarray:
    """The RGB frame at time t_s."""
    frame = (background("coffee") if base is None else base).copy()
    paste(frame, FACE_PX, face_x_at(t_s), 0.45)
    return frame


def write_video(path: str | Path, fps: float = FPS) -> Path:
    """Write the video; returns its path."""
    base = background("coffee")
    return _write(path, [frame_at(index / fps, base) for index in range(int(duration_s() * fps) + 1)], fps)


def first_person_x_at(t_s: float) -> float | None:
    """Where the first person of the two-people video is at t_s (None once they have left)."""
    times, xs = zip(*FIRST[1], strict=True)
    return float(np.interp(t_s, times, xs)) if t_s < times[-1] else None


def two_people_frame_at(t_s: float, base: np.ndarray) -> np.ndarray:
    """One frame of the two-people video: the first person alone, then someone nearer steps in, then the first leaves."""
    frame = base.copy()
    if t_s >= NEWCOMER[2]:
        paste(frame, NEWCOMER[0], NEWCOMER[1], 0.5)
    first_x = first_person_x_at(t_s)
    if first_x is not None:
        paste(frame, FIRST[0], first_x, 0.45)
    return frame


def write_two_people_video(path: str | Path, fps: float = FPS) -> Path:
    """Write the two-people video (for following the same person); returns its path."""
    base = background("rocket")
    return _write(path, [two_people_frame_at(index / fps, base) for index in range(int(TWO_PEOPLE_S * fps) + 1)], fps)


def _write(path: str | Path, frames: list[np.ndarray], fps: float) -> Path:
    """RGB frames as an MJPG video with OpenCV's built-in encoder."""
    import cv2

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fourcc = cv2.VideoWriter_fourcc(*"MJPG")  # type: ignore[attr-defined]
    writer = cv2.VideoWriter(str(out), fourcc, fps, FRAME_SIZE)
    if not writer.isOpened():
        raise OSError(f"{out}: OpenCV cannot write an MJPG video here")
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    return out


class HeadView:
    """The same scene seen by a camera on the head: a wide room, the view cut where the neck points.

    The face walks the same path in room angles (bearing = 90 + (x - 0.5) × fov), so a
    head-mounted tracker closes its loop through its own neck angle (latency included).
    """

    def __init__(self, fov_deg: float = 62.0, span_deg: float = 150.0) -> None:
        self.fov_deg = fov_deg
        self.span_deg = span_deg
        width, height = FRAME_SIZE
        self.px_per_deg = width / fov_deg
        room_width = round(span_deg * self.px_per_deg) + width
        import cv2

        self._room = cv2.resize(background("coffee"), (room_width, height), interpolation=cv2.INTER_AREA)

    def bearing_deg(self, t_s: float) -> float:
        """Where the face is at t_s, in neck degrees."""
        return 90 + (face_x_at(t_s) - 0.5) * self.fov_deg

    def frame(self, t_s: float, neck_deg: float) -> np.ndarray:
        """What the head camera sees at t_s with the neck at neck_deg."""
        width, _ = FRAME_SIZE
        room = self._room.copy()
        left_deg = 90 - self.span_deg / 2 - self.fov_deg / 2
        centre = (self.bearing_deg(t_s) - left_deg) * self.px_per_deg / room.shape[1]
        paste(room, FACE_PX, centre, 0.45)
        start = round((neck_deg - self.fov_deg / 2 - left_deg) * self.px_per_deg)
        start = max(0, min(room.shape[1] - width, start))
        return np.ascontiguousarray(room[:, start:start + width])


if __name__ == "__main__":
    print(write_video(sys.argv[1] if len(sys.argv) > 1 else "face-moving.avi"))
