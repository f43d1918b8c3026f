"""The face full screen on an HDMI/DSI display, through its Linux framebuffer (luma.core's linux_framebuffer).

The same drawing as the OLED's, in colour at the screen's size. The
framebuffer is the console's: on a Pi without a desktop it is the whole
screen; under a desktop session the compositor owns it, so use the web face
in a full-screen browser there instead.
"""

from __future__ import annotations

import re
from typing import Any

from botson.errors import ConfigError, DeviceError


def screen_device(framebuffer: str) -> Any:
    """The luma device for the framebuffer /dev/fbN; a one-line error naming it when it is wrong or missing."""
    if not re.fullmatch(r"/dev/fb\d+", framebuffer):
        raise ConfigError(f"face.framebuffer = {framebuffer!r}: allowed values are /dev/fb0, /dev/fb1, ...")
    from luma.core.device import linux_framebuffer

    try:
        return linux_framebuffer(framebuffer)
    except (OSError, AssertionError) as exc:  # no such device / its size unreadable / an unsupported colour depth
        raise DeviceError(f"face.kind = 'screen': no usable framebuffer {framebuffer} ({exc}); connect the display "
                          f"(HDMI/DSI), or set face.kind = 'web' or 'none'") from None
