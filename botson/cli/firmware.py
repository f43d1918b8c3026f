"""`botson firmware build|flash|sim`: build the body firmware, flash a board, or run it in simavr."""

from __future__ import annotations

import argparse
import signal
import time
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add `botson firmware` with its build, flash and sim sub-commands."""
    parser = subparsers.add_parser("firmware", help="build, flash or simulate the body firmware")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    build = actions.add_parser("build", help="build the firmware (arduino-mk) and print flash/RAM use")
    build.set_defaults(func=run_build)
    flash = actions.add_parser("flash", help="flash the firmware onto an Uno/Nano with avrdude")
    flash.add_argument("--port", required=True, help="serial port of the board, e.g. /dev/ttyUSB0")
    flash.add_argument("--baud", type=int, default=115200, choices=(115200, 57600),
                       help="bootloader speed (57600 for an old Nano bootloader)")
    flash.set_defaults(func=run_flash)
    sim = actions.add_parser("sim", help="run the firmware in simavr on a pty until Ctrl-C")
    sim.add_argument("--pulses", help="write measured servo pulse widths here (JSON lines, one per 20 ms frame)")
    sim.add_argument("--eeprom", help="load and save the simulated EEPROM (trims) in this file")
    sim.set_defaults(func=run_sim)


def _print_image(image: Any) -> None:
    """One line per memory: used bytes and share of the chip."""
    from botson.firmware.build import FLASH_BYTES, RAM_BYTES

    print(f"firmware: {image.elf}")
    print(f"flash: {image.flash_bytes} bytes ({100 * image.flash_bytes / FLASH_BYTES:.1f}% of {FLASH_BYTES})")
    print(f"ram:   {image.ram_bytes} bytes ({100 * image.ram_bytes / RAM_BYTES:.1f}% of {RAM_BYTES}, static)")


def run_build(args: argparse.Namespace) -> int:
    """Build the firmware and print its flash and RAM use."""
    from botson.firmware.build import build_firmware

    _print_image(build_firmware())
    return 0


def run_flash(args: argparse.Namespace) -> int:
    """Build, then flash the board on --port."""
    from botson.firmware.build import build_firmware
    from botson.firmware.flash import flash

    image = build_firmware()
    flash(image, args.port, args.baud)
    print(f"flashed {image.hex} to {args.port}")
    return 0


def _stop_on_sigterm(signum: int, frame: Any) -> None:
    """SIGTERM ends `botson firmware sim` like Ctrl-C: the harness stops and its temp folder goes."""
    raise KeyboardInterrupt


def run_sim(args: argparse.Namespace) -> int:
    """Start the firmware in simavr, print its pty path and run until Ctrl-C."""
    from botson.errors import ConfigError
    from botson.firmware.sim import FirmwareSim, FirmwareSimError

    for option, path, example in (("--pulses", args.pulses, "pulses.jsonl"), ("--eeprom", args.eeprom, "eeprom.bin")):
        if path and Path(path).is_dir():
            raise ConfigError(f"{option} {path}: is a folder; name a file, e.g. {Path(path) / example}")
    previous = signal.signal(signal.SIGTERM, _stop_on_sigterm)  # `kill`/`timeout` stop it as cleanly as Ctrl-C
    try:
        with FirmwareSim(pulses_path=args.pulses, eeprom_path=args.eeprom) as sim:
            try:  # from the first line printed, Ctrl-C is the normal way out
                print(f"pty: {sim.port}", flush=True)
                print(f"link: {sim.link}", flush=True)
                print("open it at 115200 baud (the board boots when it is opened); Ctrl-C stops", flush=True)
                while sim.running:
                    time.sleep(0.2)
            except KeyboardInterrupt:
                return 0
            raise FirmwareSimError("the simulator stopped on its own")
    finally:
        signal.signal(signal.SIGTERM, previous)
