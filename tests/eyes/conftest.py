"""Fixtures: the real mediapipe detector and the synthetic moving-face video, made once per session."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from botson.eyes.detectors import FaceDetector, make_detector
from botson.eyes.synthetic import write_video


@pytest.fixture(scope="session")
def detector() -> Iterator[FaceDetector]:
    """mediapipe's full-range face detector (the default), loaded once."""
    found = make_detector("mediapipe")
    yield found
    found.close()


@pytest.fixture(scope="session")
def face_video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The synthetic video of a face moving across the frame."""
    return write_video(tmp_path_factory.mktemp("eyes") / "face-moving.avi")


@pytest.fixture(scope="session")
def empty_video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A video of the same room with nobody in it."""
    import cv2

    from botson.eyes.scenes import FRAME_SIZE, background

    path = tmp_path_factory.mktemp("eyes") / "nobody.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 15.0, FRAME_SIZE)  # type: ignore[attr-defined]
    for name in ("coffee", "rocket", "chelsea", "brick"):
        frame = cv2.cvtColor(background(name), cv2.COLOR_RGB2BGR)
        for _ in range(15):
            writer.write(frame)
    writer.release()
    return path


@pytest.fixture(scope="session")
def two_people_video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The first person alone, someone nearer steps in beside them, the first leaves."""
    from botson.eyes.synthetic import write_two_people_video

    return write_two_people_video(tmp_path_factory.mktemp("eyes") / "two-people.avi")
