"""face.kind = "web": the face drawn on the page beside the body, following the sentiment and the voice."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import pytest

from botson.events import AudioEnded, AudioStarted, FacesSeen, SentimentKnown

from .conftest import Tab
from .harness import LiveRobot


@pytest.fixture(scope="module")
def face_robot() -> Iterator[LiveRobot]:
    """A live robot whose config asks for the web face."""
    robot = LiveRobot(**{"face.kind": "web"})
    yield robot
    robot.close()


def canvas_pixels(tab: Tab) -> str:
    """The face canvas as a data URL (its pixels)."""
    return str(tab.page.evaluate("document.getElementById('face').toDataURL()"))


def wait_until(check: Any, timeout_s: float = 10.0) -> bool:
    """Poll check() until true or the timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(0.05)
    return False


def test_the_web_face_shows_the_sentiment_and_moves_its_mouth_while_speaking(face_robot: LiveRobot, tab: Tab) -> None:
    tab.open(face_robot.url)
    tab.page.wait_for_selector("#face:not([hidden])", timeout=10_000)
    frames = tab.page.evaluate("face.frames")
    assert wait_until(lambda: tab.page.evaluate("face.frames") > frames + 5)
    face_robot.emit(SentimentKnown(sentiment="happy"))
    assert wait_until(lambda: tab.page.evaluate("face.expression") == "happy")
    happy = canvas_pixels(tab)
    face_robot.emit(SentimentKnown(sentiment="sad"))
    assert wait_until(lambda: tab.page.evaluate("face.expression") == "sad")
    assert wait_until(lambda: canvas_pixels(tab) != happy)
    face_robot.emit(AudioStarted(text="Oh no."))
    assert wait_until(lambda: tab.page.evaluate("face.mouthOpen(performance.now())") > 0)
    face_robot.emit(AudioEnded())
    assert wait_until(lambda: tab.page.evaluate("face.mouthOpen(performance.now())") == 0)
    face_robot.emit(AudioStarted(text="Hm.", audio_ms=60_000.0, loudness=[0.0] * 1200))  # real loudness: silent
    assert wait_until(lambda: tab.page.evaluate("face.speakingSinceMs") is not None)
    assert tab.page.evaluate("face.mouthOpen(performance.now())") == 0
    face_robot.emit(AudioEnded())
    face_robot.emit(FacesSeen(count=1, x=0.9))  # the person to the robot's right: its eyes look there
    assert wait_until(lambda: round(tab.page.evaluate("face.gazeX"), 2) == 0.8)
    assert tab.errors == []


def test_without_the_web_face_the_canvas_stays_hidden(live: Any, tab: Tab) -> None:
    tab.open(live.url)
    assert tab.page.evaluate("document.getElementById('face').hidden") is True
