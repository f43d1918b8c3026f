"""A camera backend for tests: plays a video file in a loop, and can be unplugged and plugged back in."""

from __future__ import annotations

from pathlib import Path

from botson.errors import DeviceError
from botson.eyes.sources import CameraLost, Frame, VideoSource


class FakeCamera:
    """Opens like a camera (DeviceError while unplugged), reads frames of a video, loses them when unplugged."""

    def __init__(self, video: Path, plugged: bool = True) -> None:
        self.video = video
        self.plugged = plugged
        self.opens = 0
        self.frames = 0

    def unplug(self) -> None:
        """Pull the cable: reads fail, opens fail."""
        self.plugged = False

    def plug(self) -> None:
        """Plug it back in."""
        self.plugged = True

    def open(self) -> FakeCameraSource:
        """What Eyes calls to open the camera."""
        if not self.plugged:
            raise DeviceError("eyes.camera = 'camera:9': no camera at /dev/video9")
        self.opens += 1
        return FakeCameraSource(self)


class FakeCameraSource:
    """One opening of the fake camera."""

    name = "camera:9"

    def __init__(self, camera: FakeCamera) -> None:
        self.camera = camera
        self._video = VideoSource(str(camera.video))

    def read(self) -> Frame | None:
        """The next frame (the video loops), CameraLost once unplugged."""
        if not self.camera.plugged:
            raise CameraLost("camera:9: no frame (unplugged?)")
        frame = self._video.read()
        if frame is None:
            self._video = VideoSource(str(self.camera.video))
            frame = self._video.read()
        assert frame is not None
        self.camera.frames += 1
        return frame

    def close(self) -> None:
        """Nothing held."""
