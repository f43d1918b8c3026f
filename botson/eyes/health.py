"""What `botson doctor` says about the eyes: the pinned engines' versions, their bundled models, cameras."""

from __future__ import annotations

import glob
import importlib.util
from pathlib import Path

from botson.eyes.detectors import versions

Finding = tuple[str, str, str]


def _mediapipe_models() -> list[str]:
    """The face-detection model files inside the installed mediapipe wheel."""
    spec = importlib.util.find_spec("mediapipe")
    if spec is None or not spec.origin:
        return []
    folder = Path(spec.origin).parent / "modules" / "face_detection"
    return sorted(p.name for p in folder.glob("*.tflite"))


def _haar_cascade() -> bool:
    """Whether OpenCV's frontal-face cascade is installed."""
    spec = importlib.util.find_spec("cv2")
    return bool(spec and spec.origin and (Path(spec.origin).parent / "data" / "haarcascade_frontalface_default.xml").is_file())


def eyes_findings() -> list[Finding]:
    """(status, what, detail) rows for the face detectors and the cameras."""
    found = versions()
    models = _mediapipe_models()
    rows: list[Finding] = []
    if found["mediapipe"] and models:
        rows.append(("ok", "eyes mediapipe", f"{found['mediapipe']}, face models {', '.join(models)}"))
    else:
        rows.append(("missing", "eyes mediapipe", "fix: make setup (mediapipe==0.10.21 on x86_64, 0.10.18 on "
                                                  "aarch64, installed --no-deps; needs a 64-bit OS)"))
    if found["opencv-python-headless"] and _haar_cascade():
        rows.append(("ok", "eyes opencv", f"opencv-python-headless {found['opencv-python-headless']}, Haar cascades"))
    else:
        rows.append(("missing", "eyes opencv", "fix: pip install opencv-python-headless==4.11.0.86"))
    rows.append(("info", "eyes scikit-image", found["scikit-image"] or "not installed (only the eyes' tests need it)"))
    rows.append(("info", "eyes picamera2", found["picamera2"] or "not installed (a Pi camera needs python3-picamera2)"))
    cameras = sorted(glob.glob("/dev/video*"))
    rows.append(("info", "eyes camera", ", ".join(cameras) + " (set eyes.camera to use one)" if cameras else
                 "no /dev/video* camera (eyes.camera is off by default; plug in a USB camera to give Botson eyes)"))
    return rows
