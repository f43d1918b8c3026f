"""A line link to the board over pyserial: a reader thread hands every line to a callback.

Kept apart from the body so the threading is in one place: the body sees
lines arrive (on its asyncio loop) and a lost() call when the port goes away.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable

import serial

LINE_MAX_CHARS = 64
"""Longest line the firmware accepts (docs/protocol.md)."""


class SerialLink:
    """An open serial port with a reader thread; on_line(text) per line, on_lost(message) once."""

    def __init__(
        self,
        port: str,
        baud: int,
        on_line: Callable[[str], None],
        on_lost: Callable[[str], None],
        write_timeout_s: float = 1.0,
    ) -> None:
        self.port = port
        self._on_line = on_line
        self._on_lost = on_lost
        self._stop = threading.Event()
        # exclusive: a second program on the port (a serial monitor, another botson) is refused, not shared
        self._serial = serial.Serial(port, baud, timeout=0.05, write_timeout=write_timeout_s, exclusive=True)
        self._thread = threading.Thread(target=self._read_loop, name=f"botson-serial {port}", daemon=True)
        self._thread.start()

    def send(self, line: str) -> None:
        """Write one line; raises serial.SerialException (or OSError) if the port is gone."""
        if len(line) > LINE_MAX_CHARS:
            raise ValueError(f"line longer than {LINE_MAX_CHARS} characters: {line[:20]}...")
        self._serial.write(line.encode("ascii") + b"\n")

    def _read_loop(self) -> None:
        """Read lines until stopped; tell on_lost if the port breaks."""
        pending = b""
        while not self._stop.is_set():
            try:
                chunk = self._serial.read(self._serial.in_waiting or 1)
            except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
                if not self._stop.is_set():
                    self._on_lost(str(exc) or type(exc).__name__)
                return
            pending += chunk
            while b"\n" in pending:
                raw, pending = pending.split(b"\n", 1)
                text = raw.replace(b"\r", b"").decode("ascii", "replace").strip()
                if text:
                    self._on_line(text)

    def close(self) -> None:
        """Stop the reader and close the port (never raises)."""
        self._stop.set()
        with contextlib.suppress(Exception):
            self._serial.cancel_read()
        self._thread.join(timeout=1.0)
        with contextlib.suppress(Exception):
            self._serial.close()
