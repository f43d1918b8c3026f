"""The body over USB serial: the real firmware (or the same firmware in simavr) via pyserial.

Waits for the READY banner (a Nano resets when the port opens), puts a
timeout on every exchange, plays built-in gestures with `PLAY name seed` and
host-library gestures by streaming `KF` lines. When the board goes away it
says so once (StageError), turns unavailable (the conversation goes on
voice-only) and retries every retry_s until the board is back.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Awaitable

from serial import SerialException

from botson.body.gesture import BUILT_IN, Gesture, GestureError, Keyframe
from botson.body.joints import REST_ANGLES, as_dict
from botson.body.keyframe_stream import kf_line, stream_frames
from botson.body.library import bundled, resolve
from botson.body.link import SerialLink
from botson.body.ports import find_port
from botson.body.replies import ASYNC_PREFIXES, BANNER, parse_angles, reply_fits
from botson.body.sim import next_seed
from botson.events import EventBus, GestureDone, GestureStarted, PoseSent, StageError

POLL_S = 0.1
"""How often the pose is read back (STATUS) while a built-in gesture plays, seconds."""

CLOSE_REST_S = 0.5
"""Longest wait for the board to accept REST when the body closes (a stop must end within 2 s), seconds."""


class SerialBody:
    """A body on a serial port ('auto' finds an Arduino/CH340 by USB id)."""

    def __init__(
        self,
        bus: EventBus,
        port: str,
        baud: int = 115200,
        seed: int | None = None,
        library: dict[str, Gesture] | None = None,
        banner_timeout_s: float = 4.0,
        reply_timeout_s: float = 1.0,
        retry_s: float = 2.0,
        stream_builtins: bool = False,
        name: str = "serial",
    ) -> None:
        self.name = name
        self.bus = bus
        self.port = port
        """The port asked for: a device path, or 'auto'."""
        self.device = "" if port == "auto" else port
        """The device actually opened (what 'auto' found)."""
        self.baud = baud
        self.seed = seed
        self.library = library if library is not None else bundled()
        self.banner_timeout_s = banner_timeout_s
        self.reply_timeout_s = reply_timeout_s
        self.retry_s = retry_s
        self.stream_builtins = stream_builtins
        """Stream even the five built-in gestures from the host library instead of PLAY."""
        self.firmware = ""
        """Firmware version from the banner, once connected."""
        self.proto = 0
        """Protocol version from the banner (NECK needs 2)."""
        self._link: SerialLink | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._replies: asyncio.Queue[str] = asyncio.Queue()
        self._banner = asyncio.Event()
        self._idle = asyncio.Event()
        self._idle.set()
        self._exchange_lock = asyncio.Lock()
        self._current = ""
        self._turn = 0
        self._plays = 0
        self._lost_reported = False
        self._tasks: set[asyncio.Task[None]] = set()
        self._retry_task: asyncio.Task[None] | None = None
        self._echo_task: asyncio.Task[None] | None = None
        self._stream_task: asyncio.Task[None] | None = None
        self._closed = False
        self._ready = False
        self._unknown_to_board: set[str] = set()
        """Library gestures the connected firmware has no table for (streamed instead)."""

    @property
    def available(self) -> bool:
        """True while connected to a board that sent its banner."""
        return self._link is not None and self._ready

    async def start(self) -> None:
        """Connect, or report the board missing once and keep retrying in the background."""
        self._loop = asyncio.get_running_loop()
        problem = await self._connect()
        if problem:
            self._report_lost(problem)
            self._start_retrying()

    async def _connect(self) -> str:
        """Open the port and wait for the banner; '' on success, else what went wrong."""
        port = find_port() if self.port == "auto" else self.port
        if not port:
            return "no Arduino or CH340 board found by USB id (serial://auto); plug it in or name the port"
        self._banner.clear()
        try:
            link = await asyncio.to_thread(SerialLink, port, self.baud, self._line_from_thread, self._lost_from_thread)
        except (OSError, ValueError, SerialException) as exc:
            if "exclusively lock" in str(exc):
                return f"{port} is in use by another program (a serial monitor, avrdude, another botson); close it"
            return f"cannot open {port}: {exc}"
        self._drain()
        self._link, self.device, self._ready = link, port, False
        if not await self._await_banner():
            self._link = None
            await asyncio.to_thread(link.close)
            return f"{port}: no 'READY botson-fw' banner within {self.banner_timeout_s:g} s (is the Botson firmware flashed?)"
        self._lost_reported, self._ready = False, True
        return ""

    async def _await_banner(self) -> bool:
        """Wait for READY (the board resets on open); if none, ask VERSION of a board that didn't reset."""
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._banner.wait(), self.banner_timeout_s)
            return True
        reply = await self._exchange("VERSION")
        return bool(reply and BANNER.match(reply) and self._remember_banner(reply))

    def _remember_banner(self, line: str) -> bool:
        """Keep the firmware version from a banner line."""
        match = BANNER.match(line)
        if match:
            self.firmware, self.proto = match.group(2), int(match.group(3))
        return bool(match)

    def _line_from_thread(self, line: str) -> None:
        """Reader thread → event loop."""
        if self._loop and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self._on_line, line)

    def _lost_from_thread(self, message: str) -> None:
        """Reader thread → event loop: the port broke."""
        if self._loop and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self._on_lost, message)

    def _on_line(self, line: str) -> None:
        """Route a line: the board's own news (DONE, READY, watchdog) or the reply to a command."""
        if not line.startswith(ASYNC_PREFIXES):
            self._replies.put_nowait(line)
        elif line.startswith("READY"):
            self._on_ready(line)
        elif line.startswith("ERR watchdog"):
            self._cancel_task(self._stream_task)
            self.bus.emit(StageError(stage="body", message="board watchdog: the stream stalled; back to rest", turn=self._turn))
        else:
            self._on_done(line.split(" ", 1)[1] if " " in line else "")

    def _on_ready(self, line: str) -> None:
        """The banner: at connect, or the board reset by itself (brown-out) and dropped what it played."""
        self._remember_banner(line)
        self._banner.set()
        if self._current:
            message = f"{self.device or self.port}: the board reset during '{self._current}'"
            self.bus.emit(StageError(stage="body", message=message, turn=self._turn))
        self._motion_ended(self._current)

    def _on_done(self, what: str) -> None:
        """DONE <gesture|stream|pose|rest>: the motion we were waiting for is over."""
        if self._current and what in (self._current, "stream", "rest"):
            self._motion_ended(self._current)
        elif not self._current:
            self._idle.set()

    def _motion_ended(self, gesture: str) -> None:
        """Back at rest: stop echoing poses, say GestureDone for a gesture."""
        self._cancel_task(self._echo_task)
        self._current = ""
        if gesture:
            self.bus.emit(PoseSent(angles_deg=as_dict(REST_ANGLES), turn=self._turn))
            self.bus.emit(GestureDone(gesture=gesture, turn=self._turn))
        self._idle.set()

    def _on_lost(self, message: str) -> None:
        """The port went away: voice-only until it's back."""
        link, self._link = self._link, None
        if link:
            self._spawn(asyncio.to_thread(link.close))
        self._cancel_task(self._stream_task)
        self._motion_ended("")
        if not self._closed:
            self._report_lost(f"{self.device or self.port}: board lost ({message})")
            self._start_retrying()

    def _report_lost(self, message: str) -> None:
        """One StageError per outage, however many retries fail."""
        if not self._lost_reported:
            self._lost_reported = True
            self.bus.emit(StageError(stage="body", message=f"{message}; going on voice-only", turn=self._turn))

    def _start_retrying(self) -> None:
        """Retry opening the port every retry_s in the background."""
        if self._retry_task is None or self._retry_task.done():
            self._retry_task = asyncio.get_running_loop().create_task(self._retry())

    async def _retry(self) -> None:
        """Reconnect loop: ends when the board is back or the body is closed."""
        while not self._closed and self._link is None:
            await asyncio.sleep(self.retry_s)
            if not self._closed and not await self._connect():
                return

    def _drain(self) -> None:
        """Forget replies nobody waited for."""
        while not self._replies.empty():
            self._replies.get_nowait()

    async def _exchange(self, line: str) -> str | None:
        """Send a line, return the board's reply; None on timeout or a lost port."""
        async with self._exchange_lock:
            link = self._link
            if link is None:
                return None
            self._drain()
            try:
                link.send(line)
            except (OSError, SerialException) as exc:
                self._on_lost(str(exc))
                return None
            try:
                return await asyncio.wait_for(self._reply_to(line), self.reply_timeout_s)
            except TimeoutError:
                if self._link is None:
                    return None  # lost meanwhile: already reported once
                self.bus.emit(StageError(stage="body", message=f"{self.device or self.port}: no reply to '{line}' within {self.reply_timeout_s:g} s", turn=self._turn))
                return None

    async def _reply_to(self, line: str) -> str:
        """The next reply that fits the command (a late reply to a cancelled exchange is skipped)."""
        while True:
            reply = await self._replies.get()
            if reply_fits(line, reply):
                return reply

    async def command(self, line: str) -> str | None:
        """Send any protocol line (STATUS, TRIMS, TRIM 6 -4, ...) and return the reply; None on timeout."""
        return await self._exchange(line)

    @property
    def busy(self) -> bool:
        """True while a gesture we started hasn't reported DONE."""
        return not self._idle.is_set()

    async def play(self, gesture: str, seed: int | None = None, turn: int = 0) -> bool:
        """Start a gesture; True once the board accepted it, False if unavailable, busy or refused."""
        if not self.available or self.busy:
            return False
        try:
            found = resolve(gesture, self.library)
        except GestureError as exc:
            self.bus.emit(StageError(stage="body", message=str(exc), turn=turn))
            return False
        chosen = seed if seed is not None else next_seed(self.seed, self._plays)
        if self.plays_builtin(found.name):
            started = await self._start(found.name, turn, self._play_builtin(found.name, chosen))
            if started or found.name not in self._unknown_to_board:
                return started
        return await self.play_keyframes(found.name, found.keyframes(chosen), turn)

    async def _start(self, name: str, turn: int, accepted: Awaitable[bool], frames: list[Keyframe] | None = None) -> bool:
        """Await the board's acceptance of a motion; GestureStarted and the pose echo if it was, else idle again."""
        self._turn, self._current = turn, name
        self._idle.clear()
        if not await accepted:
            self._current = ""
            self._idle.set()
            return False
        self._plays += 1
        self.bus.emit(GestureStarted(gesture=name, body=self.name, turn=turn))
        self._echo_task = self._spawn(self._poll_pose() if frames is None else self._echo(frames))
        return True

    async def play_keyframes(self, name: str, frames: list[Keyframe], turn: int = 0) -> bool:
        """Stream checked keyframes (a composed gesture) as KF lines; False if unavailable, busy or refused."""
        if not self.available or self.busy or not frames:
            return False
        return await self._start(name, turn, self._start_stream(frames), frames)

    def plays_builtin(self, name: str) -> bool:
        """True if this gesture is played from the firmware's own table (PLAY), not streamed.

        The board carries the whole bundled library (firmware/gestures.h); a gesture
        file of the same name loaded from elsewhere is streamed, and so is one an
        older firmware doesn't know (see _play_builtin)."""
        ours = bundled().get(name)
        return ours is not None and self.library.get(name) is ours and name not in self._unknown_to_board \
            and not self.stream_builtins

    async def _play_builtin(self, name: str, seed: int) -> bool:
        """PLAY name seed: the firmware's own table, randomized by the same seed.

        A board flashed before this gesture joined the library says `ERR unknown
        gesture`: it is remembered and streamed from then on (BUILT_IN always play)."""
        reply = await self._exchange(f"PLAY {name} {seed}")
        if reply == "ERR unknown gesture" and name not in BUILT_IN:
            self._unknown_to_board.add(name)
            return False
        return self._accepted(reply, "OK play")

    def _accepted(self, reply: str | None, ok_prefix: str) -> bool:
        """True for the OK reply; an ERR is reported, BUSY and timeouts just refuse."""
        if reply and reply.startswith(ok_prefix):
            return True
        if reply and reply.startswith("ERR"):
            self.bus.emit(StageError(stage="body", message=f"{self.device or self.port}: board said '{reply}'", turn=self._turn))
        return False

    async def _start_stream(self, frames: list[Keyframe]) -> bool:
        """Send the first keyframe (the stream starts when it's accepted); the rest streams in the background."""
        if not self._accepted(await self._exchange(kf_line(frames[0])), "OK kf"):
            return False
        self._stream_task = self._spawn(stream_frames(frames[1:], self._exchange, self._accepted))
        return True

    async def _echo(self, frames: list[Keyframe]) -> None:
        """PoseSent for each keyframe target when the board starts moving toward it (the host's copy)."""
        for frame in frames:
            self.bus.emit(PoseSent(angles_deg=as_dict(frame.angles), turn=self._turn))
            await asyncio.sleep(frame.ms / 1000)

    async def _poll_pose(self) -> None:
        """PoseSent from STATUS every POLL_S while a built-in gesture plays (the board's own table)."""
        while True:
            await asyncio.sleep(POLL_S)
            angles = parse_angles(await self._exchange("STATUS"))
            if angles and self._current:
                self.bus.emit(PoseSent(angles_deg=as_dict(angles), turn=self._turn))

    def _spawn(self, coro: object) -> asyncio.Task[None]:
        """A background task we keep a reference to (and cancel on close)."""
        task: asyncio.Task[None] = asyncio.get_running_loop().create_task(coro)  # type: ignore[arg-type]
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    def _cancel_task(self, task: asyncio.Task[None] | None) -> None:
        """Cancel a background task unless it's the one running now."""
        if task and not task.done() and task is not asyncio.current_task():
            task.cancel()

    async def look(self, neck_deg: float, ms: int = 100) -> bool:
        """NECK ms deg (protocol 2): turn the neck alone; False if unavailable, busy, refused or a proto 1 board."""
        if not self.available or self.busy or self.proto < 2:
            return False
        return await self._exchange(f"NECK {max(0, min(10000, int(ms)))} {max(0, min(180, round(neck_deg)))}") == "OK neck"

    async def wait_idle(self, timeout_s: float) -> bool:
        """Wait for the board's DONE (or for the board to vanish); False on timeout."""
        try:
            await asyncio.wait_for(self._idle.wait(), timeout_s)
        except TimeoutError:
            return False
        return True

    async def rest(self) -> None:
        """REST: cancels any gesture or stream; waits (bounded) for DONE rest."""
        self._cancel_task(self._stream_task)
        if not self.available:
            return
        self._idle.clear()
        if await self._exchange("REST") == "OK rest":
            await self.wait_idle(self.reply_timeout_s + 1.0)
        self._motion_ended(self._current)

    async def close(self) -> None:
        """Send the servos to rest (waiting CLOSE_REST_S at most), stop retrying and streaming, close the port."""
        self._closed = True
        self._cancel_task(self._stream_task)
        if self.available:
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._exchange("REST"), CLOSE_REST_S)
        for task in [*self._tasks, self._retry_task]:
            self._cancel_task(task)
        link, self._link = self._link, None
        if link:
            await asyncio.to_thread(link.close)
