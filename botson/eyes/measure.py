"""Tracking measured on a video: face position against neck angle over time, settle time, reversals."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from botson.eyes.detectors import FaceDetector
from botson.eyes.faces import nearest
from botson.eyes.sources import FrameSource, VideoSource
from botson.eyes.synthetic import HeadView, duration_s
from botson.eyes.track import CENTRE_DEG, NeckTracker, TrackSettings


@dataclass(frozen=True)
class Sample:
    """One frame of a tracking run."""

    t_s: float
    face_x: float | None
    """Detected centre of the nearest face, or None."""
    neck_deg: float
    """Where the neck was sent after this frame."""
    cpu_ms: float
    """CPU time spent on this frame (all threads), milliseconds."""
    wall_ms: float
    view_neck_deg: float = 90.0
    """Where the neck pointed when the frame was taken (a head-mounted camera sees from there)."""


def track_source(source: FrameSource, detector: FaceDetector, settings: TrackSettings) -> list[Sample]:
    """Run the tracker over every frame of a (file) source, as fast as it goes."""
    tracker = NeckTracker(settings)
    samples: list[Sample] = []
    while True:
        cpu0, wall0 = time.process_time(), time.perf_counter()
        frame = source.read()
        if frame is None:
            return samples
        faces = detector.detect(frame.rgb)
        tracker.step(frame.t_s, faces)
        face = nearest(faces)
        samples.append(Sample(frame.t_s, face.x if face else None, tracker.neck_deg,
                              (time.process_time() - cpu0) * 1000, (time.perf_counter() - wall0) * 1000))


def track_head_view(view: HeadView, detector: FaceDetector, settings: TrackSettings,
                    fps: float = 15.0) -> list[Sample]:
    """Closed loop with a head-mounted camera: each frame is cut where the neck was sent last."""
    tracker = NeckTracker(settings)
    samples: list[Sample] = []
    for index in range(int(duration_s() * fps) + 1):
        t_s = index / fps
        cpu0, wall0 = time.process_time(), time.perf_counter()
        looking_deg = tracker.neck_deg
        faces = detector.detect(view.frame(t_s, looking_deg))
        tracker.step(t_s, faces)
        face = nearest(faces)
        samples.append(Sample(t_s, face.x if face else None, tracker.neck_deg,
                              (time.process_time() - cpu0) * 1000, (time.perf_counter() - wall0) * 1000,
                              looking_deg))
    return samples


def bearing_of(x: float, fov_deg: float) -> float:
    """The neck angle that looks at a face at x with the camera fixed on the body."""
    return CENTRE_DEG + (x - 0.5) * fov_deg


@dataclass(frozen=True)
class Settling:
    """How the neck came to rest after the face stopped."""

    stop_s: float
    settle_s: float | None
    """Seconds from the stop until the neck stayed within tolerance_deg of the face; None if never."""
    reversals: int
    """Changes of direction of the neck after it settled."""


def settling(samples: list[Sample], stop_s: float, until_s: float, target_deg: float,
             tolerance_deg: float) -> Settling:
    """Settle time and reversals of the neck between a stop and the next move."""
    window = [s for s in samples if stop_s <= s.t_s < until_s]
    settled_at = None
    for index in range(len(window)):
        if all(abs(s.neck_deg - target_deg) <= tolerance_deg for s in window[index:]):
            settled_at = index
            break
    if settled_at is None:
        return Settling(stop_s, None, 0)
    return Settling(stop_s, window[settled_at].t_s - stop_s, reversals([s.neck_deg for s in window[settled_at:]]))


def reversals(angles: list[float]) -> int:
    """How many times a sequence of angles changes direction (steady stretches ignored)."""
    signs = [1 if b > a else -1 for a, b in zip(angles, angles[1:], strict=False) if b != a]
    return sum(1 for a, b in zip(signs, signs[1:], strict=False) if a != b)


def follow_two_people(video: Path, detector: FaceDetector, settings: TrackSettings) -> dict[str, Any]:
    """On the two-people video: how often the first person stays followed while someone nearer stands beside
    them (the largest face would be the newcomer), and how soon the newcomer is followed once the first left."""
    from botson.eyes.synthetic import FIRST, NEWCOMER

    tracker = NeckTracker(settings)
    source = VideoSource(str(video))
    both = kept = 0
    left_s, taken_s = FIRST[1][-1][0], None
    while (frame := source.read()) is not None:
        faces = detector.detect(frame.rgb)
        tracker.step(frame.t_s, faces)
        person = tracker.lock.person if faces else None
        if NEWCOMER[2] + 0.2 <= frame.t_s < left_s and len(faces) == 2:
            both += 1
            kept += person is not None and person.x < 0.5
        if frame.t_s >= left_s and taken_s is None and person is not None and person.x > 0.6:
            taken_s = round(frame.t_s - left_s, 2)
    return {"frames_with_both": both, "first_followed": kept, "newcomer_taken_after_s": taken_s,
            "switches": tracker.lock.switches}
