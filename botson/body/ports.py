"""Find the body's serial port by USB id (serial://auto)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

BOARD_USB_IDS: dict[tuple[int, int | None], str] = {
    (0x2341, None): "Arduino",
    (0x2A03, None): "Arduino (arduino.org)",
    (0x1A86, 0x7523): "CH340 (Nano clones)",
    (0x1A86, 0x5523): "CH341",
    (0x0403, 0x6001): "FTDI FT232 (older Nanos)",
    (0x10C4, 0xEA60): "CP210x",
}
"""USB vendor/product ids of the boards and adapters a Nano or Uno shows up as (None: any product)."""


def board_kind(vid: int | None, pid: int | None) -> str | None:
    """What a USB id is, if it's one of BOARD_USB_IDS."""
    if vid is None:
        return None
    return BOARD_USB_IDS.get((vid, pid)) or BOARD_USB_IDS.get((vid, None))


def find_port(ports: Iterable[Any] | None = None) -> str | None:
    """The device path of the first port that looks like an Arduino or CH340, or None."""
    if ports is None:
        from serial.tools import list_ports

        ports = list_ports.comports()
    for port in ports:
        if board_kind(getattr(port, "vid", None), getattr(port, "pid", None)):
            return str(port.device)
    return None
