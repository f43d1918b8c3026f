"""Triggers: a press queue fed by the Enter key, a GPIO button, the web page or a test."""

from __future__ import annotations

import asyncio
import sys
import threading

from botson.config import TriggerConfig
from botson.errors import ConfigError, DeviceError


class PressTrigger:
    """A trigger pressed by calling press(); the base of every other trigger, and the fake for tests."""

    name = "press"

    def __init__(self) -> None:
        self._loop: asyncio.AbstractEventLoop | None = None
        self._presses: asyncio.Queue[bool] | None = None
        self._early = 0
        self.closed = False

    def _queue(self) -> asyncio.Queue[bool]:
        """The press queue, bound to the running loop on first use."""
        if self._presses is None:
            self._loop = asyncio.get_running_loop()
            self._presses = asyncio.Queue()
            for _ in range(self._early):
                self._presses.put_nowait(True)
        return self._presses

    def press(self) -> None:
        """Press the button (safe from any thread)."""
        self._put(True)

    def _put(self, value: bool) -> None:
        """Queue a press (True) or a close (False) from any thread."""
        if self._presses is None or self._loop is None:
            self._early += 1 if value else 0
            self.closed = self.closed or not value
            return
        self._loop.call_soon_threadsafe(self._presses.put_nowait, value)

    async def wait(self) -> bool:
        """Wait for a press; False once closed."""
        if self.closed and self._presses is None:
            return False
        return await self._queue().get()

    def close(self) -> None:
        """End the trigger: wait() returns False."""
        self.closed = True
        self._put(False)


class KeyboardTrigger(PressTrigger):
    """Enter starts a conversation; 'q' then Enter (or end of input) quits."""

    name = "keyboard"

    def __init__(self, prompt: str = "Press Enter to talk to Botson (q to quit): ") -> None:
        super().__init__()
        self.prompt = prompt
        self._reader: threading.Thread | None = None

    async def wait(self) -> bool:
        """Show the prompt and wait for Enter."""
        self._queue()
        if self._reader is None:
            self._reader = threading.Thread(target=self._read_lines, name="keyboard", daemon=True)
            self._reader.start()
        print(self.prompt, end="", flush=True)
        return await super().wait()

    def _read_lines(self) -> None:
        """Blocking stdin reader thread."""
        for line in sys.stdin:
            if line.strip().lower() in ("q", "quit", "exit"):
                break
            self.press()
        self.close()


class GpioButtonTrigger(PressTrigger):
    """A push-button between a GPIO pin and ground (internal pull-up), through gpiozero."""

    name = "gpio"

    def __init__(self, pin: int, bounce_ms: int = 50) -> None:
        super().__init__()
        try:
            from gpiozero import Button
            from gpiozero.exc import GPIOZeroError

            self.button = Button(pin, pull_up=True, bounce_time=bounce_ms / 1000)
        except (GPIOZeroError, OSError, RuntimeError) as exc:
            raise DeviceError(
                f"trigger.gpio_pin = {pin}: cannot open the button ({exc}); on a Pi add yourself to the "
                "'gpio' group, elsewhere use trigger.kind = \"keyboard\""
            ) from None
        self.button.when_pressed = lambda *_: self.press()

    def close(self) -> None:
        """Release the pin."""
        self.button.close()
        super().close()


class HandsFreeTrigger(PressTrigger):
    """Always listening: each conversation starts when someone speaks and ends after quiet_s of quiet.

    The robot's run loop reads quiet_s; a press (the web page, a test) is still accepted."""

    name = "hands-free"

    def __init__(self, quiet_s: float = 20.0) -> None:
        super().__init__()
        self.quiet_s = quiet_s

    async def wait(self) -> bool:
        """Go straight on listening, until closed."""
        if self.closed:
            return False
        await asyncio.sleep(0)
        return not self.closed


def make_trigger(config: TriggerConfig) -> PressTrigger:
    """The trigger named by [trigger] kind."""
    if config.kind == "keyboard":
        return KeyboardTrigger()
    if config.kind == "gpio":
        return GpioButtonTrigger(config.gpio_pin)
    if config.kind == "hands-free":
        return HandsFreeTrigger(config.quiet_s)
    if config.kind == "presence":
        from botson.trigger.presence import PresenceTrigger

        return PresenceTrigger(config.presence_ms, config.absent_ms)
    if config.kind in ("web", "always"):
        trigger = PressTrigger()
        if config.kind == "always":
            trigger.press()
        return trigger
    raise ConfigError(f"trigger.kind = {config.kind!r}: allowed values are keyboard, gpio, web, always, hands-free, presence")
