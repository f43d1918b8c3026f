"""The web survey form: shows every item, refuses bad answers beside them, stores each valid one at once."""

from __future__ import annotations

import asyncio
import socket

import httpx

from botson.study.load import load_study
from botson.study.webform import SurveyForm, serve_until_done

from .conftest import PAPER_STUDY

COMPLETE = {"helpful_voice": "5", "helpful_botson": "3", "trust_preference": "3", "gestures_engagement": "4",
            "comfort": "4", "more_fun": "botson", "liked": "the dance", "gestures_meaning": ""}


def make_form() -> tuple[SurveyForm, list[tuple[str, str]]]:
    """A form for P07 whose saves are listed."""
    saved: list[tuple[str, str]] = []
    return SurveyForm(load_study(PAPER_STUDY), "P07", lambda i, v: saved.append((i, v))), saved


async def test_form_shows_items_with_anchors() -> None:
    form, _ = make_form()
    async with httpx.AsyncClient(transport=httpx.ASGITransport(app=form.app()), base_url="http://form") as client:
        page = (await client.get("/")).text
    assert page.count('type="radio" name="helpful_voice"') == 5
    assert "1 Not helpful at all" in page and "5 Extremely helpful" in page
    assert 'name="liked"' in page and "<script" not in page


async def test_bad_and_missing_answers_are_refused_valid_ones_kept() -> None:
    form, saved = make_form()
    async with httpx.AsyncClient(transport=httpx.ASGITransport(app=form.app()), base_url="http://form") as client:
        first = await client.post("/", data={"helpful_voice": "9", "helpful_botson": "3"})
        assert first.status_code == 400
        assert "answer with a whole number from 1 to 5" in first.text and "please answer this question" in first.text
        assert saved == [("helpful_botson", "3")] and not form.done.is_set()
        done = await client.post("/", data=COMPLETE)
    assert done.status_code == 200 and "Thank you" in done.text
    assert form.done.is_set()
    assert dict(saved) == {k: v for k, v in COMPLETE.items() if v}
    assert len(saved) == 7  # helpful_botson was not saved twice


async def test_served_on_loopback_until_complete() -> None:
    form, saved = make_form()
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    said: list[str] = []
    server = asyncio.create_task(serve_until_done(form, port, said.append))
    async with httpx.AsyncClient(base_url=f"http://127.0.0.1:{port}", timeout=5) as client:
        for _ in range(100):
            try:
                await client.get("/")
                break
            except httpx.ConnectError:
                await asyncio.sleep(0.05)
        assert (await client.post("/", data=COMPLETE)).status_code == 200
    await asyncio.wait_for(server, timeout=15)
    assert said == [f"survey form: open http://127.0.0.1:{port}/ on this machine"] and len(saved) == 7
