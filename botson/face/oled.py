"""The face's OLED: a small SSD1306/SH1106 display over I2C, through luma.oled."""

from __future__ import annotations

from typing import Any

from botson.errors import DeviceError


def oled_device(driver: str, port: int, address: int) -> Any:
    """The luma device for an OLED on I2C; DeviceError naming the bus when it is missing."""
    from luma.core.interface.serial import i2c
    from luma.oled import device as devices

    try:
        serial = i2c(port=port, address=address)
    except Exception as exc:  # noqa: BLE001 - luma raises its own DeviceNotFoundError/PermissionError kinds
        raise DeviceError(f"face.kind = 'oled': no I2C bus {port} at address {address:#x} ({exc}); "
                          f"enable I2C (raspi-config) and check the wiring, or set face.kind = 'none'") from None
    return getattr(devices, driver)(serial)
