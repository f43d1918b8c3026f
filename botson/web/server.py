"""The page's server: static files, a small control API and a WebSocket of every bus event.

`create_app(robot)` is a FastAPI app; `serve(robot)` runs it with uvicorn in the
caller's event loop, beside the turn loop. Turns started from the page run in
the background one at a time, so a request returns at once and the page
follows the turn through its events.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import socket
from collections import deque
from collections.abc import Awaitable, Callable, Iterator
from pathlib import Path
from typing import Any

import uvicorn
from fastapi import FastAPI, HTTPException, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel

from botson.errors import DeviceError
from botson.events import Event, StageError
from botson.web.auth import TokenGuard, resolve_token
from botson.web.camera import add_camera_routes, camera_state
from botson.web.limits import MAX_SAY_CHARS, MAX_WS_MESSAGE_BYTES, BodyLimit

STATIC_DIR = Path(__file__).parent / "static"
"""The page's HTML, JS and CSS, shipped in the package (nothing comes from the internet)."""
HISTORY_EVENTS = 500
"""Events of the current conversation replayed to a page that (re)connects."""
SEND_TIMEOUT_S = 5.0
"""Longest wait to push one event to a browser before dropping that browser's connection."""
START_TIMEOUT_S = 10.0
"""Longest wait for uvicorn to start listening."""
STOP_TIMEOUT_S = 3.0
"""Longest wait for open connections (a page's WebSocket) to finish when the server stops."""


class SayRequest(BaseModel):
    """Typed text that replaces the microphone for one turn."""

    text: str


class TurnRunner:
    """Runs one page-started turn at a time in the background; failures become StageError events."""

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        self._task: asyncio.Task[None] | None = None

    @property
    def busy(self) -> bool:
        """True while a turn started from the page is still running."""
        return self._task is not None and not self._task.done()

    def start(self, make_turn: Callable[[], Awaitable[Any]]) -> bool:
        """Start a turn unless one is running; True if started."""
        if self.busy:
            return False
        self._task = asyncio.create_task(self._run(make_turn))
        return True

    async def _run(self, make_turn: Callable[[], Awaitable[Any]]) -> None:
        """Await the turn; an error is shown on the page instead of lost."""
        try:
            await make_turn()
        except Exception as exc:  # noqa: BLE001 - the page must hear about it, the server must live on
            self.robot.bus.emit(StageError(turn=getattr(self.robot, "turn", 0), stage="web", message=str(exc)))


class EventHistory:
    """The current conversation's events (poses left out), for pages that connect late."""

    def __init__(self, bus: Any) -> None:
        self.items: deque[dict[str, Any]] = deque(maxlen=HISTORY_EVENTS)
        bus.listen(self._see)

    def _see(self, event: Event) -> None:
        """Keep the event; a new conversation starts the history again."""
        if event.kind == "pose":
            return
        if event.kind == "conversation_started":
            self.items.clear()
        self.items.append(event.to_dict())


def gesture_names(robot: Any) -> list[str]:
    """Gestures the page offers: the profile's, then any others the body knows."""
    names = [s.gesture for s in robot.profile.sentiments]
    names += list(getattr(robot.body, "gestures", None) or [])
    return list(dict.fromkeys(names))


def robot_info(robot: Any) -> dict[str, Any]:
    """What the page's header shows: profile, voice, model, body, microphone, gestures."""
    tts = getattr(robot, "tts", None)
    brain = getattr(robot, "brain", None)
    backends = getattr(brain, "backends", None) or []
    ears = getattr(robot, "ears", None)
    return {
        "profile": robot.profile.name,
        "description": robot.profile.description,
        "voice": getattr(tts, "name", "") or robot.profile.voice,
        "model": backends[0].name if backends else "",
        "body": getattr(robot.body, "name", "none"),
        "mic": getattr(ears.source, "name", "mic") if ears is not None else None,
        "gestures": gesture_names(robot),
        "sentiments": robot.profile.sentiment_names,
        "face": getattr(getattr(getattr(robot, "config", None), "face", None), "kind", "none"),
        "camera": camera_state(robot),
    }


def create_app(robot: Any, token: str | None = None, *, trigger: Any = None) -> FastAPI:
    """The page's app for one robot; with a token, every request must carry it.

    trigger: a PressTrigger that the turn loop waits on (botson run; taken from
    robot.trigger when not given); then push-to-talk presses it instead of listening here.
    """
    trigger = trigger if trigger is not None else getattr(robot, "trigger", None)
    app = FastAPI(title="Botson", docs_url=None, redoc_url=None, openapi_url=None)
    runner = TurnRunner(robot)
    history = EventHistory(robot.bus)
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    _add_page_routes(app, robot, runner, trigger)
    _add_event_stream(app, robot, history)
    app.add_middleware(BodyLimit)
    add_camera_routes(app, robot)
    app.add_middleware(TokenGuard, token=token)
    return app


def _add_page_routes(app: FastAPI, robot: Any, runner: TurnRunner, trigger: Any) -> None:
    """The page itself and the control API."""

    @app.get("/", include_in_schema=False)
    async def page() -> FileResponse:
        return FileResponse(STATIC_DIR / "index.html")

    @app.get("/api/info")
    async def info() -> dict[str, Any]:
        return robot_info(robot)

    @app.post("/api/say", status_code=202)
    async def say(request: SayRequest) -> dict[str, bool]:
        text = request.text.strip()
        if not text:
            raise HTTPException(422, "say: the text is empty")
        if len(text) > MAX_SAY_CHARS:
            raise HTTPException(413, f"say: the text is {len(text)} characters; at most {MAX_SAY_CHARS}")
        _started(runner.start(lambda: robot.reply_to_text(text)))
        return {"accepted": True}

    @app.post("/api/press", status_code=202)
    async def press() -> dict[str, bool]:
        if trigger is not None:
            trigger.press()
            return {"accepted": True}
        if getattr(robot, "ears", None) is None:
            raise HTTPException(409, "this robot has no microphone: type your message instead")
        _started(runner.start(robot.hear_and_reply))
        return {"accepted": True}

    @app.post("/api/new")
    async def new_conversation() -> dict[str, str]:
        if runner.busy:
            raise HTTPException(409, "a turn is still running: wait for it to finish")
        return {"conversation_id": await robot.new_conversation()}

    @app.post("/api/gesture/{name}")
    async def gesture(name: str) -> dict[str, bool]:
        if name not in gesture_names(robot):
            raise HTTPException(404, f"unknown gesture {name!r}: known are {', '.join(gesture_names(robot))}")
        return {"accepted": bool(await robot.body.play(name))}


def _started(started: bool) -> None:
    """Refuse a second turn while one runs."""
    if not started:
        raise HTTPException(409, "Botson is still answering: wait for the turn to finish")


def _add_event_stream(app: FastAPI, robot: Any, history: EventHistory) -> None:
    """WebSocket /ws: the conversation so far, then every bus event as JSON."""

    @app.websocket("/ws")
    async def events(websocket: WebSocket) -> None:
        await websocket.accept()
        queue = robot.bus.subscribe()
        backlog = list(history.items)
        try:
            for item in backlog:
                await websocket.send_text(json.dumps(item, default=str))
            await _forward(websocket, queue)
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            robot.bus.unsubscribe(queue)


async def _forward(websocket: WebSocket, queue: asyncio.Queue[Event]) -> None:
    """Send events until the browser goes away (noticed by reading from it)."""
    reader = asyncio.create_task(_read_until_closed(websocket))
    try:
        while not reader.done():
            getter = asyncio.create_task(queue.get())
            done, _ = await asyncio.wait({getter, reader}, return_when=asyncio.FIRST_COMPLETED)
            if getter not in done:
                getter.cancel()
                return
            text = json.dumps(getter.result().to_dict(), default=str)
            try:
                await asyncio.wait_for(websocket.send_text(text), SEND_TIMEOUT_S)
            except TimeoutError:
                return  # a page that stopped reading is dropped (it reconnects and gets the history)
    finally:
        reader.cancel()


async def _read_until_closed(websocket: WebSocket) -> None:
    """Drain what the browser sends; returns when it disconnects."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError):
        while True:
            await websocket.receive_text()


class _HostedServer(uvicorn.Server):
    """uvicorn that leaves signals to the program it runs inside (Ctrl-C stops botson, not just the page)."""

    @contextlib.contextmanager
    def capture_signals(self) -> Iterator[None]:
        yield


def bind_socket(host: str, port: int) -> socket.socket:
    """A listening socket on host:port; a busy or bad address is a one-line DeviceError."""
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
        sock = socket.socket(family, kind, proto)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
    except OSError as exc:
        raise DeviceError(f"web: cannot listen on {host}:{port} ({exc}); pick another with --port or web.port") from None
    sock.listen(64)
    sock.setblocking(False)
    return sock


class WebServer:
    """The page served by uvicorn inside the current event loop."""

    def __init__(self, robot: Any, host: str = "127.0.0.1", port: int = 8765, token: str | None = None,
                 *, trigger: Any = None, generate_token: bool = True) -> None:
        token_env = getattr(getattr(robot, "config", None), "web", None)
        env_name = getattr(token_env, "token_env", "BOTSON_WEB_TOKEN")
        self.host = host
        self.token = resolve_token(host, token, env_name, generate_token)
        self.app = create_app(robot, self.token, trigger=trigger)
        self._socket = bind_socket(host, port)
        self.port = int(self._socket.getsockname()[1])
        config = uvicorn.Config(self.app, log_level="warning", lifespan="off", ws="websockets-sansio",
                                ws_max_size=MAX_WS_MESSAGE_BYTES,
                                timeout_graceful_shutdown=int(STOP_TIMEOUT_S))
        self._server = _HostedServer(config)
        self._task: asyncio.Task[None] | None = None

    @property
    def url(self) -> str:
        """The page's address (with its token when one is needed); a wildcard bind shows the machine's name."""
        host = socket.gethostname() if self.host in ("0.0.0.0", "::") else self.host
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port}/" + (f"?token={self.token}" if self.token else "")

    async def start(self) -> None:
        """Start serving; returns once uvicorn is listening."""
        self._task = asyncio.create_task(self._server.serve(sockets=[self._socket]))
        async with asyncio.timeout(START_TIMEOUT_S):
            while not self._server.started:
                if self._task.done():
                    await self._task
                    raise DeviceError(f"web: the server on {self.host}:{self.port} stopped at start")
                await asyncio.sleep(0.02)

    async def wait(self) -> None:
        """Until the server stops; cancelling the waiter leaves uvicorn running until stop()."""
        if self._task:
            # Shielded: a cancelled uvicorn task skips its shutdown and leaves the closed
            # socket registered with the event loop, which then stalls the next connection.
            await asyncio.shield(self._task)

    async def stop(self) -> None:
        """Stop serving and close the socket."""
        self._server.should_exit = True
        if self._task:
            await asyncio.wait({self._task}, timeout=STOP_TIMEOUT_S + 2)
        self._socket.close()


async def serve(robot: Any, host: str = "127.0.0.1", port: int = 8765, token: str | None = None,
                *, trigger: Any = None) -> None:
    """Serve the page until cancelled; prints its address. Off loopback it needs (or makes) a token."""
    server = WebServer(robot, host, port, token, trigger=trigger)
    await server.start()
    print(f"botson: the page is at {server.url}", flush=True)
    try:
        await server.wait()
    finally:
        await server.stop()
