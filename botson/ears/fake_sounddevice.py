"""A stand-in for the sounddevice module, for machines without audio hardware (tests, CI).

Pass an instance as `backend=` to SoundDeviceMic or SoundDeviceSpeaker. Verbs:
add_device(), unplug(), replug(), speak_into() for the mic side, played() for the speaker side.
Streams run their callbacks from a thread at real-time pace, as PortAudio does.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from botson.audio import Audio


class PortAudioError(Exception):
    """What the real module raises for device and format errors."""


class CallbackStop(Exception):  # noqa: N818 - the real module's name
    """Raised by a callback to end its stream."""


@dataclass
class FakeDevice:
    """One pretend audio device."""

    name: str
    inputs: int
    outputs: int
    rates_hz: tuple[int, ...]
    default_rate_hz: int
    present: bool = True

    def info(self) -> dict[str, Any]:
        """The dict sounddevice.query_devices returns for a device."""
        return {"name": self.name, "max_input_channels": self.inputs if self.present else 0,
                "max_output_channels": self.outputs if self.present else 0,
                "default_samplerate": float(self.default_rate_hz)}


@dataclass
class FakeSoundDevice:
    """The parts of sounddevice Botson uses, over pretend devices."""

    devices: list[FakeDevice] = field(default_factory=list)
    _played: list[Audio] = field(default_factory=list)
    _mic_audio: list[np.ndarray] = field(default_factory=list)
    PortAudioError = PortAudioError
    CallbackStop = CallbackStop

    def add_device(self, name: str, inputs: int = 0, outputs: int = 0,
                   rates_hz: tuple[int, ...] = (16000, 22050, 44100, 48000), default_rate_hz: int = 48000) -> int:
        """Plug in a device; returns its index."""
        self.devices.append(FakeDevice(name, inputs, outputs, rates_hz, default_rate_hz))
        return len(self.devices) - 1

    def unplug(self, name: str) -> None:
        """The device vanishes: its running streams stop, new ones fail."""
        for dev in self.devices:
            if dev.name == name:
                dev.present = False

    def replug(self, name: str) -> None:
        """The device is back (same index): new streams open again."""
        for dev in self.devices:
            if dev.name == name:
                dev.present = True

    def speak_into(self, audio: Audio) -> None:
        """Sound reaching every fake mic (resampled to the stream's rate when read)."""
        self._mic_audio.append(audio.samples.astype(np.int16))

    def played(self) -> list[Audio]:
        """Everything output streams played, one Audio per stream."""
        return list(self._played)

    def query_devices(self, device: int | None = None, kind: str | None = None) -> Any:
        """A list of device dicts, or one device's dict (the default one for kind)."""
        if device is None and kind is None:
            return [d.info() for d in self.devices]
        return self._device(device, kind).info()

    def _device(self, device: int | None, kind: str | None) -> FakeDevice:
        """A present device by index, or the first one of the kind."""
        present = [d for d in self.devices if d.present]
        if device is None:
            key = "inputs" if kind == "input" else "outputs"
            matches = [d for d in present if getattr(d, key) > 0]
            if not matches:
                raise PortAudioError(f"no default {kind} device")
            return matches[0]
        if device >= len(self.devices) or not self.devices[device].present:
            raise PortAudioError(f"device {device} not found")
        return self.devices[device]

    def _check(self, device: int | None, kind: str, samplerate: float) -> FakeDevice:
        """Refuse rates the device lacks."""
        dev = self._device(device, kind)
        if int(samplerate) not in dev.rates_hz:
            raise PortAudioError(f"Invalid sample rate {samplerate} for {dev.name}")
        return dev

    def check_input_settings(self, device: int | None = None, samplerate: float = 0, **_: Any) -> None:
        """Raise PortAudioError if the input device refuses the rate."""
        self._check(device, "input", samplerate)

    def check_output_settings(self, device: int | None = None, samplerate: float = 0, **_: Any) -> None:
        """Raise PortAudioError if the output device refuses the rate."""
        self._check(device, "output", samplerate)

    def InputStream(self, device: int | None, samplerate: int, blocksize: int,  # noqa: N802 - sounddevice's name
                    callback: Callable[..., None], **_: Any) -> _FakeStream:
        """A mic stream delivering speak_into() audio, then silence."""
        dev = self._check(device, "input", samplerate)
        return _FakeStream(self, dev, samplerate, blocksize, callback, None, is_input=True)

    def OutputStream(self, device: int | None, samplerate: int, blocksize: int,  # noqa: N802 - sounddevice's name
                     callback: Callable[..., None], finished_callback: Callable[[], None] | None = None,
                     **_: Any) -> _FakeStream:
        """A speaker stream recording what its callback writes."""
        dev = self._check(device, "output", samplerate)
        return _FakeStream(self, dev, samplerate, blocksize, callback, finished_callback, is_input=False)

    def _next_mic_block(self, rate_hz: int, size: int) -> np.ndarray:
        """Pending mic audio (assumed at the stream's rate) or silence."""
        if not self._mic_audio:
            return np.zeros(size, np.int16)
        head = self._mic_audio[0]
        block, rest = head[:size], head[size:]
        if len(rest):
            self._mic_audio[0] = rest
        else:
            self._mic_audio.pop(0)
        return np.pad(block, (0, size - len(block)))


class _FakeStream:
    """A stream whose callback runs in a thread, paced in real time."""

    def __init__(self, fake: FakeSoundDevice, dev: FakeDevice, rate_hz: int, blocksize: int,
                 callback: Callable[..., None], finished: Callable[[], None] | None, is_input: bool) -> None:
        self.fake, self.dev, self.rate_hz = fake, dev, rate_hz
        self.blocksize = blocksize or rate_hz // 50
        self.callback, self.finished, self.is_input = callback, finished, is_input
        self._running = False
        self._thread: threading.Thread | None = None
        self._out: list[np.ndarray] = []

    def start(self) -> None:
        """Begin calling back."""
        self._running = True
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        """One callback per block until stopped, the callback stops, or the device vanishes."""
        start_s, count = time.monotonic(), 0
        while self._running and self.dev.present:
            try:
                self._one_block()
            except CallbackStop:
                break
            count += 1
            time.sleep(max(0.0, start_s + count * self.blocksize / self.rate_hz - time.monotonic()))
        self._running = False
        if not self.is_input and self._out:
            self.fake._played.append(Audio(np.concatenate(self._out), self.rate_hz))
        if self.finished:
            self.finished()

    def _one_block(self) -> None:
        """Call the callback with one block of input or an output buffer to fill."""
        if self.is_input:
            block = self.fake._next_mic_block(self.rate_hz, self.blocksize).reshape(-1, 1)
            self.callback(block, self.blocksize, None, None)
            return
        out = np.zeros((self.blocksize, 1), np.int16)
        try:
            self.callback(out, self.blocksize, None, None)
        finally:
            self._out.append(out[:, 0].copy())

    def stop(self) -> None:
        """Stop calling back and wait for the thread."""
        self._running = False
        if self._thread and self._thread is not threading.current_thread():
            self._thread.join(timeout=2)

    def close(self) -> None:
        """Nothing more to release."""
