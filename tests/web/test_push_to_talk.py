"""Push-to-talk from the page: the robot listens on its mic source, and the page shows the spoken turn."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from botson.demo import ensure_utterances, utterance_audio
from botson.ears.sources import FakeMic

from .conftest import Tab
from .harness import LiveRobot
from .test_page import TURN_TIMEOUT_MS, timing_on_page, turn_on_page


@pytest.fixture(scope="module")
def hearing() -> Iterator[LiveRobot]:
    """A robot whose ears hear a fake mic (whisper and the VAD are real)."""
    robot = LiveRobot(mic=FakeMic(realtime=True))
    yield robot
    robot.close()


def test_push_to_talk_listens_and_the_strip_starts_at_the_end_of_speech(hearing: LiveRobot, tab: Tab) -> None:
    tab.open(hearing.url)
    tab.page.wait_for_selector("#press:enabled")
    assert tab.page.inner_text("#info-mic") == "fake-mic"
    speech = utterance_audio(ensure_utterances()[0])  # "Hello Botson! My name is Sam."
    hearing.loop.call_soon_threadsafe(hearing.mic.play, speech)
    tab.page.click("#press")
    tab.page.wait_for_selector('.timing-row[data-turn="1"]', timeout=TURN_TIMEOUT_MS)
    heard = hearing.of_kind("transcript")[-1].text
    shown = turn_on_page(tab.page, 1)
    assert shown["you"] == heard and "sam" in heard.lower()
    assert shown["reply"] == hearing.of_kind("reply_done")[-1].text
    values = timing_on_page(tab.page, 1)["values"]
    assert {"speech_end_detected", "transcript_ready", "first_token", "turn_done"} <= set(values)
    tab.screenshot("push-to-talk")
    assert tab.errors == []
