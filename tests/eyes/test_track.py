"""Head tracking on the synthetic video: settles within 1 s of the face stopping, no hunting, centre when gone."""

from __future__ import annotations

from pathlib import Path

from botson.eyes.detectors import FaceDetector
from botson.eyes.faces import Face
from botson.eyes.measure import bearing_of, reversals, settling, track_head_view, track_source
from botson.eyes.sources import VideoSource
from botson.eyes.synthetic import HOLDS_S, HeadView, face_x_at
from botson.eyes.track import NeckTracker, TrackSettings

SETTINGS = TrackSettings(mount="body")


def _face(x: float) -> Face:
    return Face(x=x, y=0.5, w=0.2, h=0.25, score=0.9)


def test_the_neck_settles_on_the_face_within_a_second_of_it_stopping(face_video: Path, detector: FaceDetector) -> None:
    samples = track_source(VideoSource(str(face_video)), detector, SETTINGS)
    assert len(samples) > 100 and all(s.face_x is not None for s in samples)
    for stop_s, until_s in HOLDS_S:
        target = bearing_of(face_x_at(stop_s), SETTINGS.fov_deg)
        result = settling(samples, stop_s, until_s, target, SETTINGS.dead_band_deg)
        assert result.settle_s is not None and result.settle_s <= 1.0, result
        assert result.reversals <= 1, result


def test_a_head_mounted_camera_settles_too_closing_the_loop_through_the_neck(detector: FaceDetector) -> None:
    settings = TrackSettings(mount="head")
    view = HeadView(settings.fov_deg)
    samples = track_head_view(view, detector, settings)
    for stop_s, until_s in HOLDS_S:
        result = settling(samples, stop_s, until_s, view.bearing_deg(stop_s), settings.dead_band_deg)
        assert result.settle_s is not None and result.settle_s <= 1.0, result
        assert result.reversals <= 1, result


def test_the_neck_never_moves_faster_than_its_limit_and_stays_in_range(face_video: Path, detector: FaceDetector) -> None:
    samples = track_source(VideoSource(str(face_video)), detector, SETTINGS)
    for a, b in zip(samples, samples[1:], strict=False):
        assert abs(b.neck_deg - a.neck_deg) <= SETTINGS.max_speed_deg_s * (b.t_s - a.t_s) + 1e-6
    assert all(45 <= s.neck_deg <= 135 for s in samples)


def test_jitter_inside_the_dead_band_never_moves_the_neck() -> None:
    tracker = NeckTracker(SETTINGS)
    moves = [tracker.step(i / 10, [_face(0.5 + (0.03 if i % 2 else -0.03))]) for i in range(50)]
    assert moves == [None] * 50 and tracker.neck_deg == 90


def test_a_noisy_still_face_gives_at_most_one_reversal() -> None:
    import random

    rng = random.Random(7)
    tracker = NeckTracker(SETTINGS)
    angles = []
    for i in range(100):
        tracker.step(i / 10, [_face(0.75 + rng.uniform(-0.04, 0.04))])
        angles.append(tracker.neck_deg)
    assert abs(angles[-1] - bearing_of(0.75, SETTINGS.fov_deg)) <= SETTINGS.dead_band_deg
    assert reversals(angles[20:]) <= 1


def test_nobody_for_a_while_brings_the_neck_back_to_centre() -> None:
    tracker = NeckTracker(SETTINGS)
    for i in range(20):
        tracker.step(i / 10, [_face(0.9)])
    assert tracker.neck_deg > 100
    held = [tracker.step(2 + i / 10, []) for i in range(int(SETTINGS.lost_s * 10) - 1)]
    assert held == [None] * len(held), "a face missing for less than lost_s holds the neck"
    for i in range(30):
        tracker.step(2 + SETTINGS.lost_s + i / 10, [])
    assert tracker.neck_deg == 90


def test_a_paused_tracker_sends_nothing_and_resumes_from_rest() -> None:
    tracker = NeckTracker(SETTINGS)
    tracker.pause()
    assert [tracker.step(i / 10, [_face(0.9)]) for i in range(10)] == [None] * 10
    tracker.resume()
    assert tracker.step(1.1, [_face(0.9)]) is not None


def test_a_head_mounted_camera_aims_from_where_the_neck_points() -> None:
    head = NeckTracker(TrackSettings(mount="head"))
    head.neck_deg = 110
    assert head.bearing_deg(_face(0.5), head.neck_deg) == 110
    assert NeckTracker(SETTINGS).bearing_deg(_face(0.5), 110) == 90
