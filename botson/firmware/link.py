"""A small line exchange with the firmware over pyserial: send a command, read its reply.

The board also sends lines on its own (`DONE ...`, `ERR watchdog`); they are
kept in `.events` so a reply is never mistaken for one, and can be waited for.
"""

from __future__ import annotations

import time

import serial

BAUD = 115200
ASYNC_PREFIXES = ("DONE ", "ERR watchdog")
"""Lines the board sends when a motion ends, not as a reply to a command."""


class LinkTimeout(TimeoutError):
    """The board did not send the expected line in time."""


class LineLink:
    """A line-based conversation with a board (real, or the simulator's pty)."""

    def __init__(self, port: str, timeout_s: float = 2.0) -> None:
        self.serial = serial.Serial(port, BAUD, timeout=0.05)
        self.timeout_s = timeout_s
        self.events: list[str] = []
        """Asynchronous lines (DONE, ERR watchdog) seen and not yet waited for."""
        self._buffer = b""

    def read_line(self, timeout_s: float | None = None) -> str:
        """The next line from the board, without its line ending; LinkTimeout if none."""
        deadline = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while b"\n" not in self._buffer:
            if time.monotonic() > deadline:
                raise LinkTimeout(f"no line from the board within {timeout_s or self.timeout_s} s")
            self._buffer += self.serial.read(max(1, self.serial.in_waiting))
        line, self._buffer = self._buffer.split(b"\n", 1)
        return line.decode("ascii", "replace").rstrip("\r")

    def wait_banner(self, timeout_s: float = 10.0) -> str:
        """The READY banner sent after reset."""
        return self.wait_for("READY ", timeout_s)

    def send(self, data: str | bytes) -> None:
        """Send raw text or bytes (add the newline yourself)."""
        self.serial.write(data.encode("ascii") if isinstance(data, str) else data)

    def reply(self, timeout_s: float | None = None) -> str:
        """The next line that is not an asynchronous event."""
        while True:
            line = self.read_line(timeout_s)
            if line.startswith(ASYNC_PREFIXES):
                self.events.append(line)
            else:
                return line

    def command(self, line: str, timeout_s: float | None = None) -> str:
        """Send one command line and return its reply."""
        self.send(line + "\n")
        return self.reply(timeout_s)

    def wait_for(self, prefix: str, timeout_s: float) -> str:
        """The first line (already seen as an event, or new) starting with `prefix`."""
        for i, event in enumerate(self.events):
            if event.startswith(prefix):
                return self.events.pop(i)
        deadline = time.monotonic() + timeout_s
        while True:
            line = self.read_line(max(0.01, deadline - time.monotonic()))
            if line.startswith(prefix):
                return line
            self.events.append(line)

    def close(self) -> None:
        """Close the serial port."""
        self.serial.close()
