"""The page shows when the camera is on, with a loopback preview of the frame and its face boxes."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from botson.eyes.synthetic import write_video

from .conftest import Tab
from .harness import LiveRobot


@pytest.fixture(scope="module")
def seeing(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveRobot]:
    """A live robot whose camera is the synthetic face video, played in a loop (a camera that never ends)."""
    video = write_video(tmp_path_factory.mktemp("camera") / "face.avi", fps=5.0)  # the rate the eyes read at
    robot = LiveRobot(**{"eyes.camera": f"video:{video}?loop", "eyes.fps": 5.0})
    yield robot
    robot.close()


def test_the_page_shows_the_camera_on_and_its_preview(seeing: LiveRobot, tab: Tab) -> None:
    tab.open(seeing.url)
    tab.page.wait_for_selector("#info-camera.on", timeout=60_000)
    assert tab.page.text_content("#info-camera") == "ON"
    tab.page.wait_for_function("() => document.getElementById('camera-preview').naturalWidth > 0", timeout=60_000)
    preview = httpx.get(f"{seeing.url}api/camera.jpg", timeout=10)
    assert preview.status_code == 200 and preview.content[:2] == b"\xff\xd8"
    assert tab.errors == []


def test_without_a_camera_the_page_says_none_and_there_is_no_preview(live: Any, tab: Tab) -> None:
    tab.open(live.url)
    tab.page.wait_for_function("() => document.getElementById('info-camera').textContent === 'none'")
    assert tab.page.is_hidden("#camera-preview")
    assert httpx.get(f"{live.url}api/camera.jpg", timeout=10).status_code == 404


def test_frames_are_never_written_to_disk(seeing: LiveRobot, tmp_path: Path) -> None:
    events = [e.to_dict() for e in seeing.events]
    assert any(e["kind"] == "camera" and e["on"] for e in events)
    assert not any(isinstance(v, bytes) or (isinstance(v, str) and len(v) > 10_000)
                   for e in events for v in e.values()), "no frame travels in an event (the record logs them)"
