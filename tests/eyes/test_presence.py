"""The presence trigger: a face for about a second starts a conversation, none on clips without a face."""

from __future__ import annotations

from pathlib import Path

from botson.eyes.detectors import FaceDetector
from botson.eyes.faces import Face
from botson.eyes.sources import VideoSource
from botson.trigger.presence import PresenceTrigger

FACE = Face(x=0.5, y=0.5, w=0.2, h=0.25, score=0.9)


def _run(trigger: PresenceTrigger, video: Path, detector: FaceDetector) -> float | None:
    """Feed a video's detections; the time of the first start, or None."""
    source = VideoSource(str(video))
    first = None
    while (frame := source.read()) is not None:
        trigger.on_faces(frame.t_s, detector.detect(frame.rgb))
        if trigger.starts and first is None:
            first = frame.t_s
    return first


def test_no_presence_start_on_a_clip_with_no_face(empty_video: Path, detector: FaceDetector) -> None:
    trigger = PresenceTrigger()
    assert _run(trigger, empty_video, detector) is None and trigger.starts == 0


def test_a_face_in_front_for_a_second_starts_one_conversation(face_video: Path, detector: FaceDetector) -> None:
    trigger = PresenceTrigger(presence_ms=1000)
    waves = []
    trigger.on_arrival = lambda: waves.append(1)
    started_s = _run(trigger, face_video, detector)
    assert started_s is not None and 0.9 <= started_s <= 1.2
    assert trigger.starts == 1 and waves == [1] and trigger.present


def test_a_missed_frame_does_not_reset_presence_and_absence_ends_it() -> None:
    trigger = PresenceTrigger(presence_ms=1000, absent_ms=2000)
    for i in range(12):
        trigger.on_faces(i / 10, [] if i == 5 else [FACE])
    assert trigger.starts == 1
    for i in range(19):
        trigger.on_faces(1.2 + i / 10, [])
    assert not trigger.gone.is_set()
    trigger.on_faces(3.2, [])
    assert trigger.gone.is_set() and trigger.departures == 1 and not trigger.present
    for i in range(12):
        trigger.on_faces(4 + i / 10, [FACE])
    assert trigger.starts == 2, "the next person starts a new conversation"


def test_a_face_glimpsed_in_passing_starts_nothing() -> None:
    trigger = PresenceTrigger(presence_ms=1000)
    for i in range(30):
        trigger.on_faces(i / 10, [FACE] if i % 3 == 0 else [])
    assert trigger.starts == 0
