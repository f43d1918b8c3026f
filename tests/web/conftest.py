"""Fixtures: one live robot with its page for the whole session, a headless Chromium, a fresh tab per test."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from .harness import CHROMIUM, CHROMIUM_ARGS, LiveRobot

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
"""Screenshots the tests save (git-ignored)."""


@pytest.fixture(scope="session")
def live() -> Iterator[LiveRobot]:
    """The real robot, served on a free loopback port."""
    robot = LiveRobot()
    yield robot
    robot.close()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """Debian's Chromium, headless, driven by Playwright; one per module.

    Sync Playwright keeps an asyncio loop running in this thread while it is
    open; scoped to a module, it is gone before any asyncio test collected
    after the web tests starts (session-wide, those failed with "cannot be
    called from a running event loop").
    """
    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip(f"{CHROMIUM} is not installed (scripts/setup.sh installs it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


class Tab:
    """A browser tab that remembers every console error and uncaught exception."""

    def __init__(self, page: Any) -> None:
        self.page = page
        self.errors: list[str] = []
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"uncaught: {e}"))

    def open(self, url: str) -> None:
        """Load the page and wait until its WebSocket is live."""
        self.page.goto(url)
        self.page.wait_for_selector("#link.up", timeout=10_000)

    def screenshot(self, name: str) -> Path:
        """Save the whole page under tests/artifacts/."""
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        path = ARTIFACTS / f"{name}.png"
        self.page.screenshot(path=str(path), full_page=True)
        return path


@pytest.fixture
def tab(browser: Any) -> Iterator[Tab]:
    """A fresh tab (its own cookies) at a desktop size."""
    context = browser.new_context(viewport={"width": 1200, "height": 860})
    yield Tab(context.new_page())
    context.close()
