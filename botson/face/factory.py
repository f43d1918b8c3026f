"""Make the face a config names: face.kind = none | web | oled | screen."""

from __future__ import annotations

from typing import Any

from botson.config import FaceConfig
from botson.events import EventBus


def make_face(config: FaceConfig, bus: EventBus, device: Any = None) -> Any:
    """The face, not yet started (None for 'none' and 'web'); `device` replaces the display (luma's dummy in tests)."""
    if config.kind in ("none", "web"):
        return None  # the web face is drawn by the page (botson/web/static/face.js)
    from botson.face.display import DisplayFace

    if device is None and config.kind == "oled":
        from botson.face.oled import oled_device

        device = oled_device(config.oled_driver, config.i2c_port, config.i2c_address)
    elif device is None:
        from botson.face.screen import screen_device

        device = screen_device(config.framebuffer)
    return DisplayFace(bus, device, fps=config.fps)
