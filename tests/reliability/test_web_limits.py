"""Web page limits, end to end: the robot's page under clients that send too much, crowd it or never read.

Tokens and origins (no token off loopback, a wrong token, a cross-origin
request) are tested in tests/web/test_auth.py.
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import socket
from collections.abc import AsyncIterator
from pathlib import Path

import httpx
import pytest
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from botson.events import StageError
from botson.reliability.rig import Rig, start_rig
from botson.web.limits import MAX_SAY_CHARS
from botson.web.server import WebServer

CLIENTS = 100
WAIT_S = 60.0


@pytest.fixture
async def page(tmp_path: Path) -> AsyncIterator[tuple[Rig, WebServer]]:
    rig = await start_rig(tmp_path)
    server = WebServer(rig.robot, "127.0.0.1", 0)
    await server.start()
    yield rig, server
    await server.stop()
    await rig.close()


async def say(server: WebServer, text: str) -> httpx.Response:
    async with httpx.AsyncClient(timeout=WAIT_S) as client:
        return await client.post(f"http://127.0.0.1:{server.port}/api/say", json={"text": text})


async def wait_turn_done(websocket: object) -> None:
    """Read events until a turn_done."""
    async with asyncio.timeout(WAIT_S):
        while json.loads(await websocket.recv())["kind"] != "turn_done":  # type: ignore[attr-defined]
            pass


async def test_an_oversized_request_is_refused_and_the_robot_goes_on(page: tuple[Rig, WebServer]) -> None:
    rig, server = page
    async with httpx.AsyncClient(timeout=WAIT_S) as client:
        huge = await client.post(f"http://127.0.0.1:{server.port}/api/say", content=b"x" * 2_000_000,
                                 headers={"content-type": "application/json"})
    assert huge.status_code == 413
    long = await say(server, "word " * MAX_SAY_CHARS)
    assert long.status_code == 413 and f"at most {MAX_SAY_CHARS}" in long.json()["detail"]
    async with connect(f"ws://127.0.0.1:{server.port}/ws") as websocket:
        assert (await say(server, "Hello, how are you?")).status_code == 202
        await wait_turn_done(websocket)
    assert rig.heard(1) and rig.robot.turn == 1  # the refused ones never became turns


async def test_an_oversized_websocket_message_closes_that_client_only(page: tuple[Rig, WebServer]) -> None:
    _, server = page
    async with connect(f"ws://127.0.0.1:{server.port}/ws", max_size=None) as websocket:
        await websocket.send("x" * 1_000_000)
        with pytest.raises(ConnectionClosed) as closed:
            async with asyncio.timeout(WAIT_S):
                while True:
                    await websocket.recv()
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009  # message too big
    assert (await say(server, "Hello, how are you?")).status_code == 202


async def test_a_hundred_pages_at_once_all_follow_the_turn(page: tuple[Rig, WebServer]) -> None:
    rig, server = page
    sockets = [await connect(f"ws://127.0.0.1:{server.port}/ws", open_timeout=WAIT_S) for _ in range(CLIENTS)]
    try:
        assert (await say(server, "Hello, how are you?")).status_code == 202
        await asyncio.gather(*(wait_turn_done(websocket) for websocket in sockets))
    finally:
        await asyncio.gather(*(websocket.close() for websocket in sockets))
    assert rig.heard(1)


async def test_a_page_that_never_reads_is_dropped_and_the_others_carry_on(page: tuple[Rig, WebServer]) -> None:
    rig, server = page
    stuck = _never_reading_client(server.port)
    try:
        async with connect(f"ws://127.0.0.1:{server.port}/ws") as websocket:
            await asyncio.sleep(0.2)
            subscribers = len(rig.robot.bus._queues)
            for n in range(2000):  # 40 MB: more than the socket buffers hold
                rig.robot.bus.emit(StageError(stage="test", message=f"{n:05d} " + "x" * 20_000))
                if n % 100 == 0:
                    await asyncio.sleep(0)
            assert (await say(server, "Hello, how are you?")).status_code == 202
            await wait_turn_done(websocket)
            for _ in range(int(WAIT_S / 0.2)):  # dropped after SEND_TIMEOUT_S of a full socket
                if len(rig.robot.bus._queues) < subscribers:
                    break
                await asyncio.sleep(0.2)
            assert len(rig.robot.bus._queues) < subscribers
        assert rig.heard(1)
    finally:
        stuck.close()


def _never_reading_client(port: int) -> socket.socket:
    """A WebSocket handshake, then nothing read ever again (a frozen browser tab)."""
    client = socket.socket()
    client.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    client.connect(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    client.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                    f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    return client
