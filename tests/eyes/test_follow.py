"""The robot keeps following the same person: someone nearer stepping in doesn't take its head; when the person leaves, it turns to whoever is there."""

from __future__ import annotations

import asyncio
from pathlib import Path

from botson.body.sim import SimBody
from botson.config import EyesConfig
from botson.events import EventBus
from botson.eyes.detectors import FaceDetector
from botson.eyes.eyes import Eyes
from botson.eyes.faces import Face, nearest
from botson.eyes.follow import KEEP_S, PersonLock
from botson.eyes.synthetic import FIRST, NEWCOMER, TWO_PEOPLE_S

from .fake_camera import FakeCamera
from .test_eyes import KeepOpen

FIXED = EyesConfig(camera="camera:9", track=True, mount="body", fps=30.0)


def _face(x: float, w: float) -> Face:
    return Face(x=x, y=0.5, w=w, h=w, score=0.9)


def test_the_lock_keeps_the_person_it_follows_and_takes_the_nearest_once_they_are_gone() -> None:
    lock = PersonLock()
    bearing = lambda face: 90 + (face.x - 0.5) * 62  # noqa: E731 - a fixed camera with a 62 deg view
    assert lock.pick(0.0, [_face(0.3, 0.1)], bearing) == _face(0.3, 0.1)
    walking = [lock.pick(0.1 * k, [_face(0.8, 0.3), _face(0.3 + 0.01 * k, 0.1)], bearing) for k in range(1, 20)]
    assert all(face is not None and face.w == 0.1 for face in walking)  # not the larger face
    assert lock.pick(2.0, [_face(0.8, 0.3)], bearing) is None  # ours is hidden: hold
    assert lock.pick(2.0 + KEEP_S + 0.1, [_face(0.8, 0.3)], bearing) == _face(0.8, 0.3)
    assert lock.switches == 2


async def test_the_neck_stays_with_the_first_person_when_someone_nearer_steps_in(two_people_video: Path,
                                                                                detector: FaceDetector) -> None:
    bus = EventBus()
    camera = FakeCamera(two_people_video)
    eyes = Eyes(FIXED, bus, SimBody(bus, time_scale=0.05), open_source=camera.open, detector=KeepOpen(detector))
    frames: list[tuple[float, float | None, float | None, float]] = []
    switches: list[int] = []
    done = asyncio.Event()

    def record(t_s: float, faces: list[Face]) -> None:
        if frames and t_s < frames[-1][0]:
            done.set()  # the video looped
        if not done.is_set():
            person, largest = eyes.tracker.lock.person if faces else None, nearest(faces)
            frames.append((t_s, person.x if person else None, largest.x if largest else None, eyes.tracker.neck_deg))
            switches.append(eyes.tracker.lock.switches)

    eyes.listeners.append(record)
    await eyes.start()
    await asyncio.wait_for(done.wait(), 60)
    await eyes.close()
    both = [f for f in frames if NEWCOMER[2] + 0.2 <= f[0] <= FIRST[1][-1][0] - 0.1]
    assert both and all(largest is not None and largest > 0.6 for _, _, largest, _ in both)  # the largest: the newcomer
    assert all(person is not None and person < 0.5 for _, person, _, _ in both)  # followed: the first person
    assert all(neck < 90 for t, _, _, neck in both if t >= 2.0)  # the head stays turned to them
    end = [f for f in frames if f[0] >= TWO_PEOPLE_S - 0.3]
    assert end and all(person is not None and person > 0.6 and neck > 95 for _, person, _, neck in end)
    assert switches[-1] == 2  # the first person, then the newcomer once the first had left


def test_the_two_people_measurement_counts_the_frames_the_first_person_kept_the_head(two_people_video: Path,
                                                                                    detector: FaceDetector) -> None:
    from botson.eyes.measure import follow_two_people
    from botson.eyes.track import TrackSettings

    result = follow_two_people(two_people_video, detector, TrackSettings(mount="body"))
    assert result["frames_with_both"] > 30 and result["first_followed"] == result["frames_with_both"]
    assert result["newcomer_taken_after_s"] is not None and result["newcomer_taken_after_s"] <= KEEP_S + 0.5
