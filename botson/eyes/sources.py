"""Where frames come from: a camera (OpenCV/V4L2, picamera2), a video file or a folder of images.

Chosen by eyes.camera: 'camera:0', 'camera:/dev/video2', 'picamera:', 'video:FILE' ('video:FILE?loop'
plays it again and again), 'folder:DIR'.
Every source gives RGB frames scaled to a width, with a time in seconds (the file's
own clock for a video or a folder, the monotonic clock for a camera). A live camera
that stops giving frames raises CameraLost; a file simply ends (None).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from botson.errors import ConfigError, DeviceError
from botson.eyes.detectors import quiet_stderr

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff", ".ppm", ".pgm")
"""Image files a folder source reads (others are ignored)."""

KINDS = "'' (off), camera:0, camera:/dev/videoN, picamera:, video:FILE[?loop], folder:DIR"


CAMERA_FAILS_BEFORE_LOST = 5
"""Failed reads in a row (bad frames are skipped) before a camera counts as unplugged."""


class CameraLost(Exception):
    """A live camera stopped giving frames (unplugged)."""


@dataclass(frozen=True)
class Frame:
    """One RGB frame (H×W×3 uint8) and when it was taken."""

    rgb: np.ndarray
    t_s: float
    """Seconds: the file's clock for a video or folder, time.monotonic() for a camera."""


class FrameSource(Protocol):
    """Gives frames until it ends (None)."""

    name: str

    def read(self) -> Frame | None:
        """The next frame; None at the end of a file; CameraLost when a camera goes away."""
        ...

    def close(self) -> None:
        """Release the device or file."""
        ...


def scaled(rgb: np.ndarray, width: int) -> np.ndarray:
    """The frame resized to `width` pixels wide (aspect kept); unchanged when already that wide."""
    import cv2

    height, current = rgb.shape[:2]
    if current == width:
        return rgb
    return cv2.resize(rgb, (width, max(1, round(height * width / current))), interpolation=cv2.INTER_AREA)


def read_image(path: str | Path) -> np.ndarray:
    """An image file as RGB, or DeviceError in one line saying it is missing or not an image."""
    import cv2

    file = Path(path)
    if not file.is_file():
        raise DeviceError(f"{file}: no such image file")
    bgr = cv2.imread(str(file), cv2.IMREAD_COLOR)
    if bgr is None:
        raise DeviceError(f"{file}: not an image OpenCV can decode (allowed: {', '.join(IMAGE_SUFFIXES)})")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


class CameraSource:
    """A USB or V4L2 camera through OpenCV's VideoCapture."""

    def __init__(self, device: str, width: int = 320) -> None:
        import cv2

        self.name = f"camera:{device}"
        self.width = width
        self.device = device
        target: int | str = int(device) if device.isdigit() else device
        node = Path(f"/dev/video{device}" if device.isdigit() else device)
        if sys.platform.startswith("linux") and not node.exists():
            raise DeviceError(f"eyes.camera = {self.name!r}: no camera at {node}; plug one in "
                              "(`ls /dev/video*`) or leave eyes.camera empty")
        cv2.setLogLevel(0)  # silent: OpenCV's own warnings would bury the one-line error
        self._capture = cv2.VideoCapture(target)
        if not self._capture.isOpened():
            raise DeviceError(f"eyes.camera = {self.name!r}: no camera there; plug one in "
                              "(`ls /dev/video*`) or leave eyes.camera empty")

    def read(self) -> Frame | None:
        """A frame now; a frame that fails to decode is skipped; CameraLost after several in a row."""
        import cv2

        for _ in range(CAMERA_FAILS_BEFORE_LOST):
            ok, bgr = self._capture.read()
            if ok and bgr is not None:
                return Frame(scaled(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), self.width), time.monotonic())
        raise CameraLost(f"{self.name}: no frame (unplugged?)")

    def close(self) -> None:
        """Release the device."""
        self._capture.release()


class PicameraSource:
    """The Raspberry Pi camera through picamera2 (installed with the OS, not from PyPI)."""

    name = "picamera:"

    def __init__(self, width: int = 320) -> None:
        try:
            from picamera2 import Picamera2
        except ImportError:
            raise DeviceError("eyes.camera = 'picamera:': picamera2 is not installed "
                              "(on Raspberry Pi OS: sudo apt install python3-picamera2)") from None
        self.width = width
        try:
            self._camera = Picamera2()
            size = (width, round(width * 3 / 4))
            self._camera.configure(self._camera.create_video_configuration(main={"size": size, "format": "RGB888"}))
            self._camera.start()
        except (RuntimeError, IndexError, OSError) as exc:
            raise DeviceError(f"eyes.camera = 'picamera:': no Pi camera ({exc})") from None

    def read(self) -> Frame | None:
        """A frame now, or CameraLost."""
        try:
            rgb = self._camera.capture_array()
        except (RuntimeError, OSError) as exc:
            raise CameraLost(f"picamera: {exc}") from None
        return Frame(scaled(np.asarray(rgb)[:, :, :3], self.width), time.monotonic())

    def close(self) -> None:
        """Stop the camera."""
        self._camera.stop()
        self._camera.close()


class VideoSource:
    """A video file as the test camera: frames on the file's own clock (frame index / fps)."""

    def __init__(self, path: str, width: int = 320, loop: bool = False) -> None:
        import cv2

        self.name = f"video:{path}"
        self.width = width
        self.loop = loop
        """Start again at the end (a test camera that never ends): `video:FILE?loop`."""
        self.path = path
        if not Path(path).is_file():
            raise DeviceError(f"{path}: no such video file")
        self._first: np.ndarray | None = None
        with quiet_stderr():  # FFmpeg's own complaints would bury the one-line error
            self._capture = cv2.VideoCapture(path)
            ok, self._first = self._capture.read() if self._capture.isOpened() else (False, None)
        if not ok or self._first is None:
            raise DeviceError(f"{path}: not a video OpenCV can decode")
        self.fps = self._capture.get(cv2.CAP_PROP_FPS) or 25.0
        self._index = 0

    def read(self) -> Frame | None:
        """The next decodable frame, None at the end."""
        import cv2

        if self._first is not None:
            ok, bgr, self._first = True, self._first, None
        else:
            ok, bgr = self._capture.read()
        if (not ok or bgr is None) and self.loop:
            self._capture.release()
            self._capture = cv2.VideoCapture(self.path)
            ok, bgr = self._capture.read()
        if not ok or bgr is None:
            return None
        frame = Frame(scaled(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), self.width), self._index / self.fps)
        self._index += 1
        return frame

    def close(self) -> None:
        """Close the file."""
        self._capture.release()


class FolderSource:
    """A folder of images in name order as the test camera; files that don't decode are skipped."""

    def __init__(self, path: str, width: int = 320, fps: float = 10.0) -> None:
        folder = Path(path)
        self.name = f"folder:{path}"
        if not folder.is_dir():
            raise DeviceError(f"{path}: no such folder of images")
        self.files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        self.width, self.fps = width, fps
        self.skipped: list[str] = []
        """Files that failed to decode."""
        self._index = 0

    def read(self) -> Frame | None:
        """The next image that decodes, None after the last."""
        while self._index < len(self.files):
            file = self.files[self._index]
            self._index += 1
            try:
                return Frame(scaled(read_image(file), self.width), (self._index - 1) / self.fps)
            except DeviceError:
                self.skipped.append(file.name)
        return None

    def close(self) -> None:
        """Nothing to release."""


def make_source(uri: str, width: int = 320, fps: float = 10.0) -> FrameSource:
    """The frame source eyes.camera names; DeviceError (one line) if it isn't there."""
    kind, _, rest = uri.partition(":")
    if kind == "camera" and rest:
        return CameraSource(rest, width)
    if kind == "picamera":
        return PicameraSource(width)
    if kind == "video" and rest:
        path, _, option = rest.partition("?")
        return VideoSource(path, width, loop=option == "loop")
    if kind == "folder" and rest:
        return FolderSource(rest, width, fps)
    raise ConfigError(f"eyes.camera = {uri!r}: allowed values are {KINDS}")
