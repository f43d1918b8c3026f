"""The real firmware running in simavr: a context manager that builds, starts and stops it.

    with FirmwareSim() as sim:
        link = LineLink(sim.port)      # or serial.Serial(sim.port, 115200)
        ...
        frames = sim.pulses()          # measured servo pulse widths per 20 ms frame

The harness holds the chip in reset until the pty is opened, so the READY
banner reaches whoever opens it first.
"""

from __future__ import annotations

import contextlib
import json
import subprocess
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from botson.errors import BotsonError
from botson.firmware.build import build_firmware, build_harness, firmware_dir

START_TIMEOUT_S = 15.0
STOP_TIMEOUT_S = 5.0


class FirmwareSimError(BotsonError):
    """The simulator could not start or stopped on its own."""


@dataclass(frozen=True)
class PulseFrame:
    """One 20 ms servo frame as measured on the simulated pins."""

    t_ms: float
    """Simulated time since boot at the frame's first rising edge, milliseconds."""
    us: tuple[float | None, ...]
    """Pulse width per joint in firmware order, microseconds (None: no pulse)."""


def parse_pulses(text: str) -> list[PulseFrame]:
    """Frames from the harness's JSON lines (a partly written last line is skipped)."""
    frames = []
    for line in text.splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        frames.append(PulseFrame(t_ms=float(row["t_ms"]), us=tuple(row["us"])))
    return frames


class FirmwareSim:
    """The firmware ELF on a simulated ATmega328P, its UART on a pty (`.port`)."""

    def __init__(self, pulses_path: Path | str | None = None, eeprom_path: Path | str | None = None,
                 build: bool = True, wait_open: bool = True) -> None:
        self._tmp = tempfile.TemporaryDirectory(prefix="botson-sim-")
        tmp = Path(self._tmp.name)
        self.pulses_path = Path(pulses_path) if pulses_path else tmp / "pulses.jsonl"
        self.eeprom_path = Path(eeprom_path) if eeprom_path else tmp / "eeprom.bin"
        self.link = tmp / "uart0"
        """A symlink to the pty, made for this run only."""
        self.port = ""
        """The pty path (/dev/pts/N) to open at 115200 baud."""
        self._build = build
        self._wait_open = wait_open
        self._proc: subprocess.Popen[str] | None = None
        self._lines: list[str] = []

    def start(self) -> FirmwareSim:
        """Build if asked, start the harness and wait for its pty path."""
        if self._build:
            elf, harness = build_firmware().elf, build_harness()
        else:
            elf, harness = firmware_dir() / "build-uno" / "botson_fw.elf", firmware_dir() / "build-sim" / "botson-simavr"
        cmd = [str(harness), "--elf", str(elf), "--link", str(self.link),
               "--pulses", str(self.pulses_path), "--eeprom", str(self.eeprom_path)]
        if not self._wait_open:
            cmd.append("--no-wait")
        self._proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.port = self._read_pty_path()
        return self

    def _read_pty_path(self) -> str:
        """The harness's "PTY /dev/pts/N" line; later stdout is drained in a thread."""
        assert self._proc is not None and self._proc.stdout is not None
        found = threading.Event()
        port: list[str] = []

        def drain() -> None:
            assert self._proc is not None and self._proc.stdout is not None
            for line in self._proc.stdout:
                self._lines.append(line.rstrip("\n"))
                if line.startswith("PTY "):
                    port.append(line.split(maxsplit=1)[1].strip())
                    found.set()
            found.set()

        threading.Thread(target=drain, name="firmware-sim-stdout", daemon=True).start()
        if not found.wait(START_TIMEOUT_S) or not port:
            err = self._stderr_tail()
            self.stop()
            raise FirmwareSimError(f"simavr harness gave no pty: {err or 'no output'}")
        return port[0]

    def _stderr_tail(self) -> str:
        """The harness's last stderr line, once it has exited."""
        if self._proc is None or self._proc.poll() is None or self._proc.stderr is None:
            return ""
        lines = self._proc.stderr.read().strip().splitlines()
        return lines[-1] if lines else ""

    @property
    def running(self) -> bool:
        """True while the harness process runs."""
        return self._proc is not None and self._proc.poll() is None

    @property
    def booted(self) -> bool:
        """True once the chip was let out of reset (the pty was opened)."""
        return "BOOT" in self._lines

    def pulses(self) -> list[PulseFrame]:
        """Every frame measured so far."""
        if not self.pulses_path.exists():
            return []
        return parse_pulses(self.pulses_path.read_text())

    def stop(self) -> None:
        """Stop the harness (it saves EEPROM on the way out); safe to call twice."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(STOP_TIMEOUT_S)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                with contextlib.suppress(Exception):
                    stream.close()

    def __enter__(self) -> FirmwareSim:
        return self.start()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()
        self._tmp.cleanup()
