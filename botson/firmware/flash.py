"""Flash the built firmware onto an Uno/Nano with avrdude (the Arduino bootloader)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from botson.errors import DeviceError
from botson.firmware.build import FirmwareImage, FirmwareToolsMissing

BAUDS = (115200, 57600)
"""Bootloader speeds: Uno and new Nano 115200; old Nano bootloader 57600."""


def avrdude_command(image: FirmwareImage, port: str, baud: int) -> list[str]:
    """The avrdude command line that writes `image` through the bootloader on `port`."""
    return ["avrdude", "-c", "arduino", "-p", "m328p", "-P", port, "-b", str(baud), "-D", "-U", f"flash:w:{image.hex}:i"]


def avrdude_error(output: str) -> str:
    """The line of avrdude's output that says what went wrong (not its closing 'avrdude done.  Thank you.')."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    lines = [line for line in lines if not line.lower().startswith("avrdude done")]
    errors = [line for line in lines if "error" in line.lower()]
    return (errors or lines or ["no output"])[-1]


def flash(image: FirmwareImage, port: str, baud: int = 115200) -> None:
    """Write the firmware to the board on `port`; DeviceError if avrdude or the board refuses."""
    if not shutil.which("avrdude"):
        raise FirmwareToolsMissing("avrdude not found: apt-get install avrdude")
    if not Path(port).exists():
        raise DeviceError(f"serial port {port} not found: plug in the board or pass --port (e.g. /dev/ttyUSB0)")
    proc = subprocess.run(avrdude_command(image, port, baud), capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        last = avrdude_error(proc.stderr + proc.stdout)
        if "open" in last.lower():
            hint = " (is it the board's serial port? `botson doctor` lists them)"
        else:
            hint = " (old Nano bootloader? try --baud 57600)" if baud != 57600 else ""
        raise DeviceError(f"avrdude could not flash {port}: {last}{hint}")
