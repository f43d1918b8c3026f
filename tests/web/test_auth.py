"""Off loopback the page needs a token: the check itself, and a token-guarded server on loopback."""

from __future__ import annotations

import asyncio
import re
import time
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from botson.events import StageError
from botson.web.auth import WebTokenError, check_bind, is_loopback, resolve_token
from botson.web.server import WebServer, serve

from .conftest import Tab

TOKEN = "test-token-3f9a"


@pytest.mark.parametrize("host", ["127.0.0.1", "127.8.0.1", "::1", "[::1]", "localhost", "LOCALHOST"])
def test_loopback_addresses_need_no_token(host: str) -> None:
    assert is_loopback(host)
    check_bind(host, None)


@pytest.mark.parametrize("host", ["0.0.0.0", "::", "192.168.1.20", "10.0.0.5", "botson.local"])
def test_any_other_address_refuses_to_start_without_a_token(host: str) -> None:
    assert not is_loopback(host)
    with pytest.raises(WebTokenError, match="BOTSON_WEB_TOKEN"):
        check_bind(host, None)
    check_bind(host, TOKEN)


def test_the_token_comes_from_the_environment_or_is_made(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MY_TOKEN", TOKEN)
    assert resolve_token("0.0.0.0", None, "MY_TOKEN") == TOKEN
    monkeypatch.delenv("MY_TOKEN")
    made = resolve_token("0.0.0.0", None, "MY_TOKEN")
    assert made and len(made) >= 16
    assert resolve_token("127.0.0.1", None, "MY_TOKEN") is None
    with pytest.raises(WebTokenError, match="MY_TOKEN"):
        resolve_token("0.0.0.0", None, "MY_TOKEN", generate=False)


def test_the_server_refuses_a_public_address_before_binding(live: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("BOTSON_WEB_TOKEN", raising=False)
    with pytest.raises(WebTokenError):
        WebServer(live.robot, "0.0.0.0", 0, None, generate_token=False)


@pytest.fixture(scope="module")
def guarded(live: Any) -> Iterator[WebServer]:
    """A second server for the live robot, on loopback, that requires TOKEN."""
    server = live.serve_with_token(TOKEN)
    yield server
    live.call(server.stop)


def base_url(server: WebServer) -> str:
    """The server's address without the token."""
    return f"http://127.0.0.1:{server.port}"


def test_every_http_request_needs_the_token(guarded: WebServer) -> None:
    url = base_url(guarded)
    with httpx.Client(timeout=10) as client:
        assert client.get(f"{url}/").status_code == 401
        assert client.get(f"{url}/api/info?token=wrong").status_code == 401
        assert client.get(f"{url}/static/app.js").status_code == 401
        assert client.post(f"{url}/api/gesture/greeting").status_code == 401
        first = client.get(f"{url}/?token={TOKEN}")
        assert first.status_code == 200 and "botson_token" in first.headers["set-cookie"]
        assert client.get(f"{url}/api/info").status_code == 200  # the cookie from the first load
    assert httpx.get(f"{url}/api/info", headers={"X-Botson-Token": TOKEN}).status_code == 200
    assert httpx.get(f"{url}/api/info", headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 200


def test_requests_from_another_site_are_refused(guarded: WebServer) -> None:
    response = httpx.post(f"{base_url(guarded)}/api/say?token={TOKEN}", json={"text": "hi"},
                          headers={"Origin": "http://evil.example"})
    assert response.status_code == 403


def test_the_websocket_needs_the_token(live: Any, guarded: WebServer) -> None:
    ws_url = f"ws://127.0.0.1:{guarded.port}/ws"
    with pytest.raises(InvalidStatus):
        connect(ws_url, open_timeout=10).close()
    with connect(f"{ws_url}?token={TOKEN}", open_timeout=10) as socket:
        live.emit(StageError(stage="test", message="hello through the guard"))
        while True:
            message = socket.recv(timeout=10)
            if "hello through the guard" in message:
                break


def test_the_page_works_when_opened_with_its_token(guarded: WebServer, tab: Tab) -> None:
    tab.open(guarded.url)
    tab.page.wait_for_selector("#gestures button")
    assert tab.page.inner_text("#info-profile") == "botson"
    assert tab.errors == []



async def start_serving(robot: Any) -> asyncio.Task[None]:
    """serve() as botson run starts it: a task beside the turn loop."""
    return asyncio.create_task(serve(robot, "127.0.0.1", 0))


async def cancel(task: asyncio.Task[None]) -> bool:
    """Cancel a task as botson run does at quit; True if it ended in time."""
    task.cancel()
    await asyncio.wait({task}, timeout=10)
    return task.done()


def test_serve_prints_its_address_and_stops_when_cancelled(live: Any, capsys: pytest.CaptureFixture[str]) -> None:
    task = live.call(lambda: start_serving(live.robot))
    printed, deadline = "", time.monotonic() + 10
    while not (found := re.search(r"the page is at (http://127\.0\.0\.1:(\d+)/)", printed)):
        assert time.monotonic() < deadline, printed
        time.sleep(0.05)
        printed += capsys.readouterr().out
    assert httpx.get(f"{found[1]}api/info", timeout=10).status_code == 200
    with connect(f"ws://127.0.0.1:{found[2]}/ws", open_timeout=10):  # a page is still watching
        assert live.call(lambda: cancel(task))
