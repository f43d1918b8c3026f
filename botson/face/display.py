"""The face on a display luma drives (an OLED over I2C, a screen's Linux framebuffer), redrawn at a steady rate.

Any luma device works, so tests use luma.core's dummy device, which keeps
the last frame as an image. The redraw runs in the event loop: one Pillow
drawing of the device's size and mode and one device write per frame.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any

from botson.events import EventBus
from botson.face.draw import draw_face
from botson.face.state import FaceAnimator

FACE_FPS = 15.0
"""Frames a second drawn on the display."""


class DisplayFace:
    """Draws the animated face on a luma device (OLED, framebuffer, dummy); verbs for tests: frames(), draw_now()."""

    def __init__(self, bus: EventBus, device: Any, fps: float = FACE_FPS, seed: int = 0) -> None:
        self.bus, self.device, self.fps = bus, device, fps
        self.animator = FaceAnimator(seed)
        self._frames = 0
        self._task: asyncio.Task[None] | None = None
        self._started_s = time.monotonic()
        bus.listen(lambda event: self.animator.on_event(event, self._now_s()))

    def _now_s(self) -> float:
        """Seconds since the face started (the animator's clock)."""
        return time.monotonic() - self._started_s

    def frames(self) -> int:
        """How many frames were drawn."""
        return self._frames

    def draw_now(self) -> None:
        """Draw one frame of the face as it is now."""
        image = draw_face(self.animator.state_at(self._now_s()), self.device.size, self.device.mode)
        self.device.display(image)
        self._frames += 1

    async def start(self) -> None:
        """Begin redrawing at fps."""
        self._task = asyncio.get_running_loop().create_task(self._run())

    async def _run(self) -> None:
        """Redraw on one timeline (late frames don't add up)."""
        period_s = 1.0 / self.fps
        next_s = time.monotonic()
        while True:
            self.draw_now()
            next_s += period_s
            await asyncio.sleep(max(next_s - time.monotonic(), 0.0))

    async def close(self) -> None:
        """Stop redrawing and blank the display."""
        if self._task:
            self._task.cancel()
            await asyncio.gather(self._task, return_exceptions=True)
        self.device.clear()
