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


async def test_through_the_robot_a_face_starts_a_conversation_with_a_wave(face_video: Path) -> None:
    import asyncio

    from botson.body.sim import SimBody
    from botson.config import load_config
    from botson.conversation import build_robot
    from botson.conversation.robot import _person_left
    from botson.events import EventBus
    from botson.profile import load_profile
    from botson.trigger.presence import attach_presence
    from botson.voice.speakers import RecordingSpeaker

    config = load_config(None, {"eyes.camera": f"video:{face_video}", "eyes.fps": 30.0, "voice.tts": "espeak",
                                "trigger.kind": "presence", "trigger.absent_ms": 500})
    bus = EventBus()
    body = SimBody(bus, time_scale=0.05)
    robot = build_robot(config, load_profile("botson"), speaker=RecordingSpeaker(realtime=False), body=body,
                        bus=bus, with_ears=False)
    trigger = PresenceTrigger(config.trigger.presence_ms, config.trigger.absent_ms)
    attach_presence(trigger, robot)
    await robot.start()
    try:
        assert await asyncio.wait_for(trigger.wait(), timeout=60)
        await body.wait_idle(30)
        assert body.played()[:1] == ["greeting"]
        assert not _person_left(trigger)
        trigger.on_faces(1000.0, [])  # nobody for far longer than absent_ms
        assert _person_left(trigger)
    finally:
        await robot.close()
