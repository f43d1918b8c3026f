"""A fake board on a pty pair that speaks protocol v1, with verbs for tests.

It resets (prints READY) whenever the host opens the port, as a Nano does on
DTR: inotify reports every open of the pty slave (a pty has no DTR line, and
guessing opens from the master's read errors raced under load); unplug() makes the port vanish (the host's reads fail), replug() brings
it back at the same path. Gestures, poses and streamed keyframes take their
time (scaled by time_scale) and end with DONE.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import select
import struct
import tempfile
import threading
import time
from collections import deque
from pathlib import Path

GESTURE_S = {"greeting": 0.6, "happy": 0.5, "sad": 0.8, "serious": 0.7, "dance": 0.9}
"""How long the fake's built-in gestures take, seconds (before time_scale)."""
IN_OPEN = 0x20
IN_NONBLOCK = os.O_NONBLOCK
_libc = ctypes.CDLL(None, use_errno=True)


def watch_opens(path: str) -> int:
    """An inotify descriptor that becomes readable each time someone opens path."""
    fd = _libc.inotify_init1(IN_NONBLOCK)
    if fd < 0 or _libc.inotify_add_watch(fd, path.encode(), IN_OPEN) < 0:
        raise OSError(ctypes.get_errno(), f"inotify on {path}")
    return fd


def count_opens(fd: int) -> int:
    """How many open events are waiting on an inotify descriptor (consumes them)."""
    opens = 0
    with contextlib.suppress(BlockingIOError):
        data = os.read(fd, 4096)
        while len(data) >= 16:
            _wd, mask, _cookie, length = struct.unpack_from("iIII", data)
            opens += bool(mask & IN_OPEN)
            data = data[16 + length:]
    return opens


class FakeBoard:
    """A thread acting as the firmware on the far end of a pty."""

    def __init__(self, banner: bool = True, banner_delay_s: float = 0.2, time_scale: float = 1.0) -> None:
        self.banner = banner
        """Print READY when the host opens the port (False: a board that never resets)."""
        self.banner_delay_s = banner_delay_s
        self.time_scale = time_scale
        self.mute = False
        """Swallow commands without replying (to test timeouts)."""
        self.garbage = False
        """Answer every line with noise (a wrong baud rate, another sketch flashed)."""
        self.mute_after_kf: int | None = None
        """Go mute after this many KF lines (the host then stalls and the watchdog fires)."""
        self._dir = Path(tempfile.mkdtemp(prefix="botson-fakeboard-"))
        self.port = str(self._dir / "ttyFAKE")
        self._lock = threading.Lock()
        self._received: list[str] = []
        self._sent: list[str] = []
        self._master: int | None = None
        self._watch: int | None = None
        self._banner_due = 0.0
        self._motion = ""
        self._motion_end = 0.0
        self._queue: deque[float] = deque()
        self._stream_end = False
        self._last_kf = 0.0
        self.resets = 0
        self._stop = threading.Event()
        self._plug()
        self._thread = threading.Thread(target=self._run, daemon=True, name="fake-board")
        self._thread.start()

    # verbs for tests
    def received(self) -> list[str]:
        """Every line the host sent, in order."""
        with self._lock:
            return list(self._received)

    def sent(self) -> list[str]:
        """Every line the board sent, in order."""
        with self._lock:
            return list(self._sent)

    def unplug(self) -> None:
        """Pull the USB cable: the pty goes away and the path disappears."""
        with self._lock:
            master, self._master = self._master, None
            watch, self._watch = self._watch, None
            self._motion = ""
            self._queue.clear()
        Path(self.port).unlink(missing_ok=True)
        for fd in (master, watch):
            if fd is not None:
                os.close(fd)

    def reset(self) -> None:
        """The board resets by itself (a brown-out when the servos draw too much): motion dropped, READY again."""
        self._on_open()

    def replug(self) -> None:
        """Plug the cable back in: a fresh pty at the same path."""
        self._plug()

    def close(self) -> None:
        """Stop the board thread and remove the pty."""
        self._stop.set()
        self._thread.join(timeout=2)
        self.unplug()
        with contextlib.suppress(OSError):
            self._dir.rmdir()

    def _plug(self) -> None:
        """A new pty whose slave the host will open through our stable symlink."""
        master, slave = os.openpty()
        name = os.ttyname(slave)
        os.close(slave)
        os.set_blocking(master, False)  # select says readable (HUP) and the host opens: a blocking read would hang
        watch = watch_opens(name)
        with self._lock:
            self._master, self._watch = master, watch
        Path(self.port).unlink(missing_ok=True)
        os.symlink(name, self.port)

    # the board
    def _run(self) -> None:
        """Read lines, reset on each open of the port, end motions on time."""
        pending = b""
        while not self._stop.is_set():
            master, watch = self._master, self._watch
            if master is None or watch is None:
                time.sleep(0.02)
                continue
            try:
                ready, _, _ = select.select([master, watch], [], [], 0.01)
                if watch in ready and count_opens(watch):
                    self._on_open()
                    pending = b""
                data = os.read(master, 1024) if master in ready else b""
            except BlockingIOError:
                data = b""
            except OSError:  # no host holds the port (EIO), or it was just unplugged
                time.sleep(0.02)
                continue
            pending += data
            while b"\n" in pending:
                raw, pending = pending.split(b"\n", 1)
                self._on_line(raw.replace(b"\r", b"").decode("ascii", "replace"))
            self._tick()

    def _on_open(self) -> None:
        """The host opened the port: DTR resets the board."""
        self.resets += 1
        self._motion = ""
        self._queue.clear()
        if self.banner:
            self._banner_due = time.monotonic() + self.banner_delay_s

    def _send(self, line: str) -> None:
        """Write a line to the host (lost if nobody listens)."""
        master = self._master
        if master is None:
            return
        with self._lock:
            self._sent.append(line)
        with contextlib.suppress(OSError):
            os.write(master, line.encode() + b"\r\n")

    def _tick(self) -> None:
        """Banner due? Motion over? Stream frame done? Watchdog?"""
        now = time.monotonic()
        if self._banner_due and now >= self._banner_due:
            self._banner_due = 0.0
            self._send("READY botson-fw 0.0.0-fake proto=1 joints=7")
        if self._motion == "stream":
            self._tick_stream(now)
        elif self._motion and now >= self._motion_end:
            what, self._motion = self._motion, ""
            self._send(f"DONE {what}")

    def _tick_stream(self, now: float) -> None:
        """Play queued frames; DONE stream after KF END; watchdog when the host stalls."""
        if self._queue and now >= self._motion_end:
            self._motion_end = now + self._queue.popleft() * self.time_scale
        if not self._stream_end and now - self._last_kf > 0.5:
            self._queue.clear()
            self._send("ERR watchdog")
            self._start("rest", 0.1)
        elif self._stream_end and not self._queue and now >= self._motion_end:
            self._motion = ""
            self._send("DONE stream")

    def _start(self, what: str, seconds: float) -> None:
        """Begin a timed motion."""
        self._motion = what
        self._motion_end = time.monotonic() + seconds * self.time_scale

    def _on_line(self, line: str) -> None:
        """Answer one command."""
        with self._lock:
            self._received.append(line)
        if line.startswith("KF ") and self.mute_after_kf is not None:
            self.mute_after_kf -= 1
            self.mute = self.mute or self.mute_after_kf < 0
        if not line.strip() or self.mute:
            return
        if self.garbage:
            self._send("\x7f#?K~ 0x1b")
            return
        words = line.split()
        if len(words) == 1 and words[0] in "abcde":
            words = ["PLAY", list(GESTURE_S)[ord(words[0]) - ord("a")]]
        handler = getattr(self, f"_cmd_{words[0].lower()}", None) if words[0].isupper() else None
        self._send(handler(words[1:]) if handler else "ERR unknown command")

    def _cmd_play(self, args: list[str]) -> str:
        """PLAY name [seed]."""
        if self._motion:
            return "BUSY"
        if not args or args[0] not in GESTURE_S:
            return "ERR unknown gesture"
        self._start(args[0], GESTURE_S[args[0]])
        return f"OK play {args[0]} {args[1] if len(args) > 1 else 0}"

    def _cmd_kf(self, args: list[str]) -> str:
        """KF ms a0..a6, or KF END."""
        self._last_kf = time.monotonic()
        if args == ["END"]:
            if self._motion != "stream":
                return "ERR not streaming"
            self._stream_end = True
            return "OK kf end"
        if len(args) != 8:
            return "ERR need 8 numbers"
        if self._motion not in ("", "stream") or len(self._queue) >= 8:
            return "BUSY"
        if not self._motion:
            self._motion, self._stream_end, self._motion_end = "stream", False, 0.0
        self._queue.append(int(args[0]) / 1000)
        return "OK kf"

    def _cmd_rest(self, args: list[str]) -> str:
        """REST: cancel everything, DONE rest soon."""
        self._queue.clear()
        self._start("rest", 0.1)
        return "OK rest"

    def _cmd_status(self, args: list[str]) -> str:
        """STATUS."""
        state = {"": "idle", "stream": "stream", "rest": "pose"}.get(self._motion, "gesture")
        return f"STATUS state={state} angles=90,90,90,90,90,90,90 attached=0"

    def _cmd_version(self, args: list[str]) -> str:
        """VERSION."""
        return "VERSION botson-fw 0.0.0-fake proto=1"
