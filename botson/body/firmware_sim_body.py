"""firmware-sim://: the real firmware running in simavr, driven through the serial body over its pty."""

from __future__ import annotations

import asyncio
import contextlib
from typing import Any

from botson.body.serial_body import SerialBody
from botson.events import EventBus, StageError


class FirmwareSimBody(SerialBody):
    """A SerialBody whose board is botson.firmware.sim.FirmwareSim, started with the body and stopped with it."""

    def __init__(self, bus: EventBus, seed: int | None = None, build: bool = True, **options: Any) -> None:
        options.setdefault("banner_timeout_s", 10.0)
        options.setdefault("reply_timeout_s", 2.0)
        super().__init__(bus, port="", seed=seed, name="firmware-sim", **options)
        self._sim: Any = None
        self._build = build
        """Rebuild the firmware and harness (make, incremental) before starting."""

    async def start(self) -> None:
        """Start the emulated board, then connect to its pty; never raises (voice-only if it can't start)."""
        try:
            self._sim = await asyncio.to_thread(_enter_sim, self._build)
        except Exception as exc:  # noqa: BLE001 - any failure to build/run the sim means voice-only
            reason = (str(exc).strip().splitlines() or [type(exc).__name__])[-1]
            self.bus.emit(StageError(stage="body", message=f"firmware-sim: cannot start the simulator ({reason}); going on voice-only"))
            return
        self.port = str(self._sim.port)
        await super().start()

    def unplug(self) -> None:
        """Stop the emulated board, as if its USB cable were pulled (the body goes voice-only)."""
        if self._sim is not None:
            self._sim.stop()

    def pulses(self) -> list[Any]:
        """Servo pulse frames measured by the simulator so far (botson.firmware.sim.PulseFrame)."""
        return list(self._sim.pulses()) if self._sim is not None else []

    async def close(self) -> None:
        """Disconnect, then stop the emulated board."""
        await super().close()
        sim, self._sim = self._sim, None
        if sim is not None:
            with contextlib.suppress(Exception):
                await asyncio.to_thread(sim.__exit__, None, None, None)


def _enter_sim(build: bool) -> Any:
    """A started FirmwareSim (imported lazily: it needs the firmware built and simavr)."""
    from botson.firmware.sim import FirmwareSim  # type: ignore[import-not-found,unused-ignore]

    sim = FirmwareSim(build=build)
    sim.__enter__()
    return sim
