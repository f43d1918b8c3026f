"""Regenerate docs/screenshot.png: a spoken turn (push-to-talk, fake mic), a typed one, a wave mid-swing.

Run from the repository root: .venv/bin/python -m tests.web.make_screenshot
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

from botson.demo import ensure_utterances, utterance_audio
from botson.ears.sources import FakeMic

from .drawing import drawn_pose
from .harness import CHROMIUM, CHROMIUM_ARGS, LiveRobot

OUT = Path(__file__).resolve().parents[2] / "docs" / "screenshot.png"
TURN_TIMEOUT_MS = 120_000


def say(page: object, text: str, turn: int) -> None:
    """Type a message and wait until its turn is on the timing strip."""
    page.fill("#say-text", text)  # type: ignore[attr-defined]
    page.press("#say-text", "Enter")  # type: ignore[attr-defined]
    page.wait_for_selector(f'.timing-row[data-turn="{turn}"]', timeout=TURN_TIMEOUT_MS)  # type: ignore[attr-defined]


def main() -> int:
    """Drive the live page and save the picture."""
    live = LiveRobot(mic=FakeMic(realtime=True), **{"voice.tts": "piper", "brain.timeout_s": 90.0})
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1200, "height": 820})
            page.goto(live.url)
            page.wait_for_selector("#link.up")
            live.loop.call_soon_threadsafe(live.mic.play, utterance_audio(ensure_utterances()[0]))
            page.click("#press")
            page.wait_for_selector('.timing-row[data-turn="1"]', timeout=TURN_TIMEOUT_MS)
            say(page, "Thank you! Can you do a little dance for me?", 2)
            page.click("#gestures button[data-gesture=greeting]")
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline:  # wait for the arm to be well up
                pose = drawn_pose(page)
                if max(abs(pose["left_arm"] - 90), abs(pose["right_arm"] - 90)) > 50:
                    break
                time.sleep(0.02)
            page.screenshot(path=str(OUT))
            browser.close()
    finally:
        live.close()
    print(f"saved {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
