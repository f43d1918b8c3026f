"""A stand-in for the sounddevice module, for machines without audio hardware (tests, CI).

Pass an instance as `backend=` to SoundDeviceMic or SoundDeviceSpeaker. Verbs:
add_device(), unplug(), replug(), speak_into() for the mic side, played() for the speaker side,
place_in_room() to let the mics hear the speakers through a simulated room (ears.room).
Streams run their callbacks from a thread at real-time pace, as PortAudio does, and pass
PortAudio's time stamps (inputBufferAdcTime, outputBufferDacTime, currentTime, seconds).
An output stream has a device latency, as a real one: its callback fills a block `latency`
before the block reaches the device (outputBufferDacTime is that far ahead of currentTime),
the block sounds in the room at its DAC time, and a stream stopped from its callback plays
out what it has buffered before finished_callback. `latency="low"` or `"high"` (PortAudio's
default) picks the device's low or high suggested latency; a stream's `latency` attribute
is what it got (the suggested latency plus one block), as PortAudio reports it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.room import Room

PLAYED_KEEP = 20
"""Output streams played() remembers, newest last (a long soak must not grow by every reply)."""
PLAYED_KEEP_BLOCKS = 6000
"""Blocks of one stream's output played() keeps, the newest (a stream open for a whole soak must not grow)."""
LOW_LATENCY_S = 0.010
HIGH_LATENCY_S = 0.100
"""A fake output device's suggested latencies, seconds (PortAudio's ALSA defaults are about 9 and 35 ms on a
hardware device; through a sound server's 'default' device, 'high' is often 100 ms or more)."""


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
    low_latency_s: float = LOW_LATENCY_S
    high_latency_s: float = HIGH_LATENCY_S

    def info(self) -> dict[str, Any]:
        """The dict sounddevice.query_devices returns for a device."""
        return {"name": self.name, "max_input_channels": self.inputs if self.present else 0,
                "max_output_channels": self.outputs if self.present else 0,
                "default_samplerate": float(self.default_rate_hz)}


@dataclass
class FakeSoundDevice:
    """The parts of sounddevice Botson uses, over pretend devices."""

    devices: list[FakeDevice] = field(default_factory=list)
    _outputs: list[tuple[int, list[np.ndarray]]] = field(default_factory=list)
    _mic_audio: list[np.ndarray] = field(default_factory=list)
    room: Room | None = None
    """Where the devices are: mics hear the speakers' echo and the person through it."""
    _room_start_s: float = 0.0
    _started: dict[str, int] = field(default_factory=lambda: {"input": 0, "output": 0})
    PortAudioError = PortAudioError
    CallbackStop = CallbackStop

    def add_device(self, name: str, inputs: int = 0, outputs: int = 0,
                   rates_hz: tuple[int, ...] = (16000, 22050, 44100, 48000), default_rate_hz: int = 48000) -> int:
        """Plug in a device; returns its index."""
        self.devices.append(FakeDevice(name, inputs, outputs, rates_hz, default_rate_hz))
        return len(self.devices) - 1

    def unplug(self, name: str) -> None:
        """The device vanishes: its running streams stop, new ones fail; speech on its way into a mic is lost."""
        for dev in self.devices:
            if dev.name == name:
                dev.present = False
                if dev.inputs:
                    self._mic_audio.clear()

    def replug(self, name: str) -> None:
        """The device is back (same index): new streams open again."""
        for dev in self.devices:
            if dev.name == name:
                dev.present = True

    def speak_into(self, audio: Audio) -> None:
        """Sound reaching every fake mic (in a room: the person says it now)."""
        if self.room is not None:
            self.room.say(audio)
            return
        self._mic_audio.append(audio.samples.astype(np.int16))

    def place_in_room(self, room: Room) -> Room:
        """From now on mics hear the room (speakers' echo, the person, noise) and speakers play into it."""
        self.room, self._room_start_s = room, time.monotonic()
        return room

    def room_index(self, at_s: float) -> int:
        """The room's sample index at monotonic time at_s."""
        return round((at_s - self._room_start_s) * SPEECH_RATE_HZ)

    def played(self) -> list[Audio]:
        """What output streams played so far, one Audio per stream, the running ones included (the newest
        PLAYED_KEEP; silence between playbacks included, as a device plays it)."""
        played = [(rate, list(blocks)) for rate, blocks in list(self._outputs)]
        return [Audio(np.concatenate(blocks) if blocks else np.zeros(0, np.int16), rate) for rate, blocks in played]

    def streams_started(self, kind: str = "output") -> int:
        """How many streams of the kind were started so far ('input' or 'output')."""
        return self._started[kind]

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
                     latency: str | float | None = None, **_: Any) -> _FakeStream:
        """A speaker stream recording what its callback writes, `latency` ahead of its device."""
        dev = self._check(device, "output", samplerate)
        stream = _FakeStream(self, dev, samplerate, blocksize, callback, finished_callback, is_input=False)
        stream.latency = stream.block_s + _suggested_latency_s(dev, latency)
        return stream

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


def _suggested_latency_s(dev: FakeDevice, latency: str | float | None) -> float:
    """The latency a stream asked for: 'low', 'high' (also None, sounddevice's default) or seconds."""
    if latency is None or latency == "high":
        return dev.high_latency_s
    if latency == "low":
        return dev.low_latency_s
    if isinstance(latency, str):
        raise PortAudioError(f"latency {latency!r}: allowed values are 'low', 'high' or seconds")
    return float(latency)


@dataclass(frozen=True)
class StreamTime:
    """PortAudio's time stamps for one callback, seconds on the stream's clock (monotonic here)."""

    inputBufferAdcTime: float  # noqa: N815 - PortAudio's names
    outputBufferDacTime: float  # noqa: N815
    currentTime: float  # noqa: N815


class _RoomLink:
    """One stream's contiguous place on the room's clock, with a resampler to or from 16 kHz."""

    def __init__(self, fake: FakeSoundDevice, rate_hz: int, start_s: float, to_room: bool) -> None:
        import soxr

        assert fake.room is not None
        self.room = fake.room
        self.cursor = fake.room_index(start_s)
        self.rate_hz = rate_hz
        source, target = (rate_hz, SPEECH_RATE_HZ) if to_room else (SPEECH_RATE_HZ, rate_hz)
        # a speaker's block reaches the room at once, as at a DAC (soxr's HQ stream would hold it back 30-65 ms)
        quality = "QQ" if to_room else "HQ"
        self._resampler = (soxr.ResampleStream(source, target, 1, dtype="int16", quality=quality)
                           if rate_hz != SPEECH_RATE_HZ else None)
        self._pending = np.zeros(0, np.int16)

    def play(self, block: np.ndarray) -> None:
        """A speaker block goes into the room at this stream's cursor."""
        samples = self._resampler.resample_chunk(block) if self._resampler else block
        self.room.play(samples, self.cursor)
        self.cursor += len(samples)

    def hear(self, size: int) -> np.ndarray:
        """A mic block of size samples at the stream's rate, heard from the room."""
        count = round(size * SPEECH_RATE_HZ / self.rate_hz)
        heard = self.room.hear(self.cursor, count)
        self.cursor += count
        if self._resampler is None:
            return heard
        self._pending = np.concatenate([self._pending, self._resampler.resample_chunk(heard)])
        if len(self._pending) < size:  # the resampler's start-up delay: silence, once
            self._pending = np.concatenate([np.zeros(size - len(self._pending), np.int16), self._pending])
        block, self._pending = self._pending[:size], self._pending[size:]
        return block


class _FakeStream:
    """A stream whose callback runs in a thread, paced in real time."""

    def __init__(self, fake: FakeSoundDevice, dev: FakeDevice, rate_hz: int, blocksize: int,
                 callback: Callable[..., None], finished: Callable[[], None] | None, is_input: bool) -> None:
        self.fake, self.dev, self.rate_hz = fake, dev, rate_hz
        self.blocksize = blocksize or rate_hz // 50
        self.block_s = self.blocksize / rate_hz
        self.latency = 0.0 if is_input else self.block_s
        """Seconds from a callback to its block at the device (output) or from capture to the callback (input)."""
        self.callback, self.finished, self.is_input = callback, finished, is_input
        self._running = False
        self._thread: threading.Thread | None = None
        self._out: list[np.ndarray] = []
        self._room: _RoomLink | None = None

    def start(self) -> None:
        """Begin calling back."""
        self._running = True
        kind = "input" if self.is_input else "output"
        self.fake._started[kind] += 1
        if not self.is_input:
            self.fake._outputs.append((self.rate_hz, self._out))
            del self.fake._outputs[:-PLAYED_KEEP]
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        """One callback per block until stopped, the callback stops, or the device vanishes.

        An input block is delivered once it has been captured; an output block is asked for
        `latency` before it reaches the device, and its sound enters the room at that time.
        A callback's CallbackStop lets the buffered blocks play out before finished."""
        start_s, count = time.monotonic(), 0
        block_s = self.block_s
        ahead_s = 0.0 if self.is_input else self.latency
        if self.fake.room is not None:
            self._room = _RoomLink(self.fake, self.rate_hz, start_s + ahead_s, to_room=not self.is_input)
        while self._running and self.dev.present:
            if self.is_input:
                _sleep_until(start_s + (count + 1) * block_s)
            try:
                self._one_block(start_s + count * block_s + ahead_s)
            except CallbackStop:
                _sleep_until(start_s + (count + 1) * block_s + ahead_s)  # the device plays out its buffer
                break
            count += 1
            if not self.is_input:
                _sleep_until(start_s + count * block_s)
        self._running = False
        if self.finished:
            self.finished()

    def _one_block(self, first_sample_s: float) -> None:
        """Call the callback with one block of input or an output buffer to fill."""
        stamp = StreamTime(first_sample_s, first_sample_s, time.monotonic())
        if self.is_input:
            block = self._room.hear(self.blocksize) if self._room else self.fake._next_mic_block(
                self.rate_hz, self.blocksize)
            self.callback(block.reshape(-1, 1), self.blocksize, stamp, None)
            return
        out = np.zeros((self.blocksize, 1), np.int16)
        try:
            self.callback(out, self.blocksize, stamp, None)
        finally:
            self._out.append(out[:, 0].copy())
            del self._out[:-PLAYED_KEEP_BLOCKS]
            if self._room:
                self._room.play(out[:, 0].copy())

    def stop(self) -> None:
        """Stop calling back and wait for the thread."""
        self._running = False
        if self._thread and self._thread is not threading.current_thread():
            self._thread.join(timeout=2)

    def close(self) -> None:
        """Nothing more to release."""


def _sleep_until(due_s: float) -> None:
    """Sleep until monotonic time due_s (at once if it has passed)."""
    time.sleep(max(0.0, due_s - time.monotonic()))
