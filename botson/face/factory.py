"""Make the face a config names: face.kind = none | web | oled | screen."""

from __future__ import annotations

from typing import Any

from botson.config import FaceConfig
from botson.errors import ConfigError
from botson.events import EventBus


def make_face(config: FaceConfig, bus: EventBus, device: Any = None) -> Any:
    """The face, not yet started (None for 'none'); `device` replaces the OLED (luma's dummy in tests)."""
    if config.kind in ("none", "web"):
        return None  # the web face is drawn by the page (botson/web/static/face.js)
    if config.kind == "oled":
        from botson.face.oled import OledFace, oled_device

        return OledFace(bus, device or oled_device(config.oled_driver, config.i2c_port, config.i2c_address))
    raise ConfigError(f"face.kind = {config.kind!r} is not built yet; allowed values that work are none, web, oled")
