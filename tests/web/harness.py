"""A real robot (sim body, embedded brain, espeak to memory) served on a free loopback port in a thread."""

from __future__ import annotations

import asyncio
import concurrent.futures
import threading
from collections.abc import Awaitable, Callable
from typing import Any, TypeVar

from botson.body.sim import SimBody
from botson.config import load_config
from botson.conversation import Robot, build_robot
from botson.events import Event, EventBus
from botson.profile import load_profile
from botson.voice.speakers import RecordingSpeaker
from botson.web.server import WebServer

T = TypeVar("T")
CALL_TIMEOUT_S = 60.0

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


class LiveRobot:
    """The robot and its page, running in their own event loop; verbs to drive them from a test."""

    def __init__(self, mic: Any = None, **overrides: Any) -> None:
        self.mic = mic
        """An AudioSource for the ears (a FakeMic); None builds a robot without ears, as here."""
        self.overrides = {"voice.tts": "espeak", "brain.seed": 7, "body.seed": 3, **overrides}
        """Config overrides (dotted keys): espeak and fixed seeds unless told otherwise."""
        self.loop = asyncio.new_event_loop()
        self.events: list[Event] = []
        self._thread = threading.Thread(target=self.loop.run_forever, name="botson-web", daemon=True)
        self._thread.start()
        self.robot: Robot = self.call(self._build)
        self.server: WebServer = self.call(lambda: self._serve(None))
        self.url = self.server.url

    async def _build(self) -> Robot:
        """The real robot with the simulated body; ears only when given a mic (this machine has none)."""
        config = load_config(None, self.overrides)
        bus = EventBus()
        bus.listen(self.events.append)
        robot = build_robot(config, load_profile("botson"), bus=bus, body=SimBody(bus),
                            speaker=RecordingSpeaker(realtime=True), source=self.mic,
                            with_ears=self.mic is not None)
        await robot.start()
        return robot

    async def _serve(self, token: str | None) -> WebServer:
        """Serve the page on a free loopback port."""
        server = WebServer(self.robot, "127.0.0.1", 0, token)
        await server.start()
        return server

    def serve_with_token(self, token: str) -> WebServer:
        """A second server for the same robot that needs a token."""
        return self.call(lambda: self._serve(token))

    def call(self, make: Callable[[], Awaitable[T]]) -> T:
        """Run a coroutine in the robot's loop and wait for its result."""
        async def wrapped() -> T:
            return await make()

        future: concurrent.futures.Future[T] = asyncio.run_coroutine_threadsafe(wrapped(), self.loop)
        return future.result(CALL_TIMEOUT_S)

    def emit(self, event: Event) -> None:
        """Put an event on the robot's bus, as a stage would."""
        self.loop.call_soon_threadsafe(self.robot.bus.emit, event)

    def of_kind(self, kind: str) -> list[Any]:
        """Events of one kind seen so far."""
        return [e for e in list(self.events) if e.kind == kind]

    def close(self) -> None:
        """Stop the server and the robot, then the loop."""
        self.call(self.server.stop)
        self.call(self.robot.close)
        self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(10)
