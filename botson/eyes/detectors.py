"""Face detectors whose models ship inside their wheels: mediapipe's (full and short range), OpenCV's Haar.

Every detector takes an RGB uint8 frame and returns Faces in fractions of the frame.
Chosen by measurement (`botson eval eyes`): mediapipe full range by default.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from botson.errors import ConfigError, DeviceError
from botson.eyes.faces import Face

DETECTORS = ("mediapipe", "mediapipe-short", "haar")
"""Detector names eyes.detector accepts."""


class FaceDetector(Protocol):
    """RGB frame → faces."""

    name: str

    def detect(self, rgb: np.ndarray) -> list[Face]:
        """The faces in one frame (H×W×3, uint8, RGB)."""
        ...

    def close(self) -> None:
        """Free the model."""
        ...


class MediapipeDetector:
    """mediapipe's legacy face detection solution (BlazeFace); full range finds far and off-centre faces."""

    def __init__(self, full_range: bool = True, min_score: float = 0.6) -> None:
        os.environ.setdefault("GLOG_minloglevel", "2")  # mediapipe's C++ log lines would mix with --json output
        try:
            from mediapipe.python.solutions import face_detection
        except ImportError as exc:
            raise DeviceError(f"eyes.detector = mediapipe: mediapipe is not installed ({exc}); run `make setup`") from None
        self.name = "mediapipe" if full_range else "mediapipe-short"
        self.min_score = min_score
        with quiet_stderr():  # TFLite's start-up lines would bury a one-line error or mix with --json
            self._model = face_detection.FaceDetection(model_selection=1 if full_range else 0,
                                                       min_detection_confidence=min_score)
            self._model.process(np.zeros((64, 64, 3), np.uint8))

    def detect(self, rgb: np.ndarray) -> list[Face]:
        """Boxes from mediapipe's relative bounding boxes, clipped to the frame."""
        result = self._model.process(np.ascontiguousarray(rgb))
        return [face for d in result.detections or [] if (face := _mediapipe_face(d, self.min_score))]

    def close(self) -> None:
        """Release the graph."""
        self._model.close()


@contextlib.contextmanager
def quiet_stderr() -> Iterator[None]:
    """Send file descriptor 2 to /dev/null for a while (C++ libraries log there directly)."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def _mediapipe_face(detection: Any, min_score: float) -> Face | None:
    """A Face from one mediapipe detection, or None below the score threshold."""
    score = float(detection.score[0]) if detection.score else 0.0
    box = detection.location_data.relative_bounding_box
    left, top = max(0.0, box.xmin), max(0.0, box.ymin)
    right, bottom = min(1.0, box.xmin + box.width), min(1.0, box.ymin + box.height)
    if score < min_score or right <= left or bottom <= top:
        return None
    return Face(x=(left + right) / 2, y=(top + bottom) / 2, w=right - left, h=bottom - top, score=score)


class HaarDetector:
    """OpenCV's frontal-face Haar cascade (ships in opencv-python-headless < 5); no score, so 1.0."""

    name = "haar"

    def __init__(self, min_size_px: int = 20) -> None:
        import cv2

        path = cv2.data.haarcascades + "haarcascade_frontalface_default.xml"  # type: ignore[attr-defined]
        self._cascade = cv2.CascadeClassifier(path)
        if self._cascade.empty():
            raise DeviceError(f"eyes.detector = haar: cannot load {path}")
        self.min_size_px = min_size_px

    def detect(self, rgb: np.ndarray) -> list[Face]:
        """Cascade boxes on the grey frame, as fractions."""
        import cv2

        grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        height, width = grey.shape
        boxes = self._cascade.detectMultiScale(grey, scaleFactor=1.1, minNeighbors=5,
                                               minSize=(self.min_size_px, self.min_size_px))
        return [Face(x=(bx + bw / 2) / width, y=(by + bh / 2) / height, w=bw / width, h=bh / height, score=1.0)
                for bx, by, bw, bh in boxes]

    def close(self) -> None:
        """Nothing to free."""


def make_detector(name: str, min_score: float = 0.6) -> FaceDetector:
    """The detector eyes.detector names."""
    if name == "mediapipe":
        return MediapipeDetector(full_range=True, min_score=min_score)
    if name == "mediapipe-short":
        return MediapipeDetector(full_range=False, min_score=min_score)
    if name == "haar":
        return HaarDetector()
    raise ConfigError(f"eyes.detector = {name!r}: allowed values are {', '.join(DETECTORS)}")


@dataclass(frozen=True)
class Timed:
    """Faces in one frame and how long finding them took."""

    faces: list[Face]
    ms: float
    """Detection time, milliseconds."""


def detect_timed(detector: FaceDetector, rgb: np.ndarray) -> Timed:
    """Detect and measure the time taken."""
    started = time.perf_counter()
    faces = detector.detect(rgb)
    return Timed(faces, (time.perf_counter() - started) * 1000)


def versions() -> dict[str, str]:
    """Installed versions of the eyes' engines ('' when missing), for botson doctor."""
    from importlib.metadata import PackageNotFoundError, version

    found = {}
    for package in ("mediapipe", "opencv-python-headless", "scikit-image", "picamera2"):
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = ""
    return found
