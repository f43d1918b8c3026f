"""Build the firmware ELF/HEX with arduino-mk (gestures.h generated first) and the simavr harness with cc."""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from botson.errors import BotsonError

ARDUINO_MK = Path("/usr/share/arduino/Arduino.mk")
AVR_BIN = Path("/usr/share/arduino/hardware/tools/avr/bin")
SIMAVR_HEADER = Path("/usr/include/simavr/sim_avr.h")
FLASH_BYTES = 32768
"""ATmega328P flash (the Uno/Nano bootloader takes 512 of it)."""
RAM_BYTES = 2048
"""ATmega328P SRAM."""


class FirmwareToolsMissing(BotsonError):
    """A tool needed to build or simulate the firmware is not installed."""


class FirmwareBuildError(BotsonError):
    """make failed on the firmware or the harness."""


@dataclass(frozen=True)
class FirmwareImage:
    """A built firmware: where its files are and how much of the chip it uses."""

    elf: Path
    hex: Path
    flash_bytes: int
    """Program memory used (.text + .data), bytes."""
    ram_bytes: int
    """Static RAM used (.data + .bss), bytes; the stack takes from the rest."""


def firmware_dir() -> Path:
    """The firmware sources: $BOTSON_FIRMWARE_DIR, else firmware/ beside the botson package."""
    env = os.environ.get("BOTSON_FIRMWARE_DIR")
    path = Path(env) if env else Path(__file__).resolve().parents[2] / "firmware"
    if not (path / "botson_fw.ino").is_file():
        raise BotsonError(f"firmware sources not found at {path}: run from a Botson checkout or set BOTSON_FIRMWARE_DIR")
    return path


def missing_build_tools() -> list[str]:
    """Debian packages missing for a firmware build (empty when it can build)."""
    missing = []
    if not shutil.which("make"):
        missing.append("make")
    if not ARDUINO_MK.is_file():
        missing.append("arduino-mk")
    if not (AVR_BIN / "avr-gcc").exists() and not shutil.which("avr-gcc"):
        missing.append("gcc-avr avr-libc")
    if not Path("/usr/share/arduino/hardware/arduino/avr/cores/arduino").is_dir():
        missing.append("arduino-core-avr")
    return missing


def missing_sim_tools() -> list[str]:
    """Debian packages missing for the simavr harness (empty when it can build and run)."""
    missing = missing_build_tools()
    if not shutil.which("cc"):
        missing.append("gcc")
    if not SIMAVR_HEADER.is_file():
        missing.append("libsimavr-dev libsimavrparts1 libelf-dev")
    return missing


def _require(missing: list[str]) -> None:
    """Raise FirmwareToolsMissing naming the apt packages to install."""
    if missing:
        raise FirmwareToolsMissing(f"firmware tools missing: apt-get install {' '.join(missing)}")


@contextlib.contextmanager
def _build_lock(root: Path) -> Iterator[None]:
    """Hold an exclusive lock on the firmware's build folders (tests and bodies may build at once)."""
    lock_dir = root / "build-sim"
    lock_dir.mkdir(exist_ok=True)
    with open(lock_dir / ".build.lock", "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _make(directory: Path, *targets: str) -> str:
    """Run make in `directory` under the build lock; its output, or FirmwareBuildError with its tail."""
    with _build_lock(firmware_dir()):
        proc = subprocess.run(["make", *targets], cwd=directory, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise FirmwareBuildError(f"make failed in {directory}: {tail}")
    return proc.stdout


def memory_use(elf: Path) -> tuple[int, int]:
    """(flash_bytes, ram_bytes) of an AVR ELF, from avr-size's Berkeley format."""
    tool = AVR_BIN / "avr-size" if (AVR_BIN / "avr-size").exists() else Path(shutil.which("avr-size") or "avr-size")
    out = subprocess.run([str(tool), "--format=berkeley", str(elf)], capture_output=True, text=True, check=True).stdout
    text, data, bss = (int(v) for v in out.splitlines()[1].split()[:3])
    return text + data, data + bss


def generate_gestures(root: Path) -> None:
    """Regenerate root/gestures.h from the host's gesture files (written only when its text changes)."""
    from botson.firmware.gestures_h import write_header

    with _build_lock(root):
        write_header(root / "gestures.h")


def build_firmware() -> FirmwareImage:
    """Build (incrementally) the firmware for an Uno/Nano, its gesture tables generated first."""
    _require(missing_build_tools())
    root = firmware_dir()
    generate_gestures(root)
    _make(root)
    elf = root / "build-uno" / "botson_fw.elf"
    flash_bytes, ram_bytes = memory_use(elf)
    return FirmwareImage(elf=elf, hex=elf.with_suffix(".hex"), flash_bytes=flash_bytes, ram_bytes=ram_bytes)


def build_harness() -> Path:
    """Build (incrementally) the simavr harness; the path of its executable."""
    _require(missing_sim_tools())
    root = firmware_dir()
    _make(root / "simavr")
    return root / "build-sim" / "botson-simavr"
