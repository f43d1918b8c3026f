"""Audio sources: a WAV file played as a mic would, a fake mic for tests, and a real mic.

Every source yields FRAME_MS frames of 16 kHz mono int16 and keeps `position_ms`,
the amount of audio it has yielded, so the endpointer can say where speech was.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections import deque
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, read_wav
from botson.devices import pick_rate, rescan_devices, resolve_device, sounddevice_backend
from botson.ears.base import FRAME_MS
from botson.errors import DeviceError

FRAME_SAMPLES = SPEECH_RATE_HZ * FRAME_MS // 1000
"""Samples in one frame at 16 kHz."""


def _silence_frame() -> np.ndarray:
    """One frame of digital silence."""
    return np.zeros(FRAME_SAMPLES, np.int16)


MAX_BACKLOG_MS = 100
"""A paced source that falls further behind than this restarts its clock, milliseconds."""


class _Pacer:
    """Sleeps so that frame n is released at start + n * FRAME_MS (real-time pacing without drift)."""

    def __init__(self, realtime: bool) -> None:
        self.realtime = realtime
        self._start_s: float | None = None
        self._count = 0

    async def wait(self) -> None:
        """Wait until the next frame is due; without pacing, just let other tasks run."""
        if not self.realtime:
            await asyncio.sleep(0)
            return
        behind_s = 0.0 if self._start_s is None else time.monotonic() - (
            self._start_s + self._count * FRAME_MS / 1000.0)
        if self._start_s is None or behind_s > MAX_BACKLOG_MS / 1000.0:
            # Nobody read for a while (the robot was talking): restart the clock instead of
            # bursting the backlog, as a live mic whose unread frames were dropped would.
            self._start_s, self._count = time.monotonic(), 0
        self._count += 1
        due_s = self._start_s + self._count * FRAME_MS / 1000.0
        await asyncio.sleep(max(0.0, due_s - time.monotonic()))


class WavSource:
    """Plays a WAV file as a microphone would: successive listens continue where the last one stopped."""

    def __init__(self, path: str | Path, realtime: bool = True) -> None:
        self.name = f"wav:{path}"
        self.audio = read_wav(path)
        self.realtime = realtime
        self.position_ms = 0.0
        self._cursor = 0
        self._muted = False
        self._closed = False
        self._pacer = _Pacer(realtime)

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The file's frames from the cursor to the end (last one padded with silence)."""
        samples = self.audio.samples
        while not self._closed and self._cursor < len(samples):
            await self._pacer.wait()
            frame = samples[self._cursor : self._cursor + FRAME_SAMPLES]
            if len(frame) < FRAME_SAMPLES:
                frame = np.concatenate([frame, np.zeros(FRAME_SAMPLES - len(frame), np.int16)])
            self._cursor += FRAME_SAMPLES
            self.position_ms += FRAME_MS
            yield _silence_frame() if self._muted else frame

    def mute(self, muted: bool) -> None:
        """While muted, frames are silence."""
        self._muted = muted

    def close(self) -> None:
        """End the stream."""
        self._closed = True


class FakeMic:
    """A microphone for tests: queue speech with play()/silence(); yields silence when idle; never ends until close()."""

    def __init__(self, realtime: bool = False, name: str = "fake-mic", echo_free: bool = False) -> None:
        self.name = name
        self.realtime = realtime
        self.echo_free = echo_free
        """True: it hears only what play() queues, never the robot (a mic behind a perfect echo
        canceller), so the robot may keep listening while it speaks (full duplex)."""
        self.position_ms = 0.0
        self._queue: deque[np.ndarray] = deque()
        self._pending = np.zeros(0, np.int16)
        self._muted = False
        self._closed = False
        self._pacer = _Pacer(realtime)
        self.heard_while_muted_ms = 0.0
        """Audio that arrived while muted, milliseconds (tests check the robot did not hear itself)."""

    def play(self, audio: Audio) -> None:
        """Queue audio as if someone spoke it into the mic."""
        self._queue.append(audio.resampled(SPEECH_RATE_HZ).samples.astype(np.int16))

    def play_wav(self, path: str | Path) -> None:
        """Queue a WAV file (any format read_wav accepts)."""
        self.play(read_wav(path))

    def silence(self, duration_ms: float) -> None:
        """Queue explicit silence."""
        self.play(Audio.silence(duration_ms))

    @property
    def muted(self) -> bool:
        """True while mute(True) is in force."""
        return self._muted

    @property
    def queued_ms(self) -> float:
        """Audio still waiting to be heard, milliseconds."""
        samples = len(self._pending) + sum(len(q) for q in self._queue)
        return 1000.0 * samples / SPEECH_RATE_HZ

    def _next_frame(self) -> np.ndarray:
        """The next frame of queued audio, or silence when nothing is queued."""
        while len(self._pending) < FRAME_SAMPLES and self._queue:
            self._pending = np.concatenate([self._pending, self._queue.popleft()])
        if not len(self._pending):
            return _silence_frame()
        frame, self._pending = self._pending[:FRAME_SAMPLES], self._pending[FRAME_SAMPLES:]
        if len(frame) < FRAME_SAMPLES:
            frame = np.concatenate([frame, np.zeros(FRAME_SAMPLES - len(frame), np.int16)])
        return frame

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """Frames until close(); silence when nothing is queued, like a real mic in a quiet room."""
        while not self._closed:
            await self._pacer.wait()
            frame = self._next_frame()
            self.position_ms += FRAME_MS
            if self._muted:
                self.heard_while_muted_ms += FRAME_MS if frame.any() else 0.0
                frame = _silence_frame()
            yield frame

    def mute(self, muted: bool) -> None:
        """While muted, frames are silence."""
        self._muted = muted

    def close(self) -> None:
        """End the stream."""
        self._closed = True


class FrameAssembler:
    """Turns device blocks at any rate into whole 16 kHz frames (soxr streaming resampler when needed)."""

    def __init__(self, device_rate_hz: int) -> None:
        self.device_rate_hz = device_rate_hz
        self._resampler: Any = None
        if device_rate_hz != SPEECH_RATE_HZ:
            import soxr

            self._resampler = soxr.ResampleStream(device_rate_hz, SPEECH_RATE_HZ, 1, dtype="int16")
        self._pending = np.zeros(0, np.int16)

    def push(self, block: np.ndarray) -> list[np.ndarray]:
        """Add one device block (mono int16); return the frames it completes."""
        if self._resampler is not None:
            block = self._resampler.resample_chunk(block.astype(np.int16))
        self._pending = np.concatenate([self._pending, block.astype(np.int16)])
        count = len(self._pending) // FRAME_SAMPLES
        frames = [self._pending[i * FRAME_SAMPLES : (i + 1) * FRAME_SAMPLES] for i in range(count)]
        self._pending = self._pending[count * FRAME_SAMPLES :]
        return frames


def device_time_ms(stamp: Any, field: str, fallback_offset_ms: float) -> float:
    """now_ms of a callback's buffer from PortAudio's stamps (field against currentTime), or now + fallback."""
    from botson.events import now_ms

    now = now_ms()
    at_s, current_s = getattr(stamp, field, 0.0), getattr(stamp, "currentTime", 0.0)
    if at_s and current_s:
        return now + 1000.0 * (float(at_s) - float(current_s))
    return now + fallback_offset_ms


class CaptureClock:
    """Capture times of successive 16 kHz frames, contiguous unless the device's stamps jump (a dropped block)."""

    RESYNC_MS = 40.0

    def __init__(self) -> None:
        self._next_ms: float | None = None
        self._pending_ms = 0.0

    def block(self, captured_ms: float, block_ms: float) -> float:
        """A device block captured from captured_ms: the capture time of the next frame to complete."""
        if self._next_ms is None or abs(captured_ms - (self._next_ms + self._pending_ms)) > self.RESYNC_MS:
            self._next_ms = captured_ms - self._pending_ms
        self._pending_ms += block_ms
        return self._next_ms

    def frame_taken(self) -> float:
        """One frame was completed: the next frame's capture time."""
        assert self._next_ms is not None
        self._next_ms += FRAME_MS
        self._pending_ms -= FRAME_MS
        return self._next_ms


class SoundDeviceMic:
    """A real microphone through sounddevice: 16 kHz, or the device's rate resampled with soxr."""

    QUEUE_FRAMES = 100
    """At most this many frames (2 s) wait unread; older ones are dropped."""
    UNMUTE_TAIL_MS = 150
    """After unmuting, frames stay silent this long (the speaker's buffer and the room's echo)."""
    LOST_AFTER_S = 2.0
    """No audio for this long: the mic is gone (DeviceError; the next frames() opens it again)."""

    def __init__(self, device: str | int = "default", backend: Any = None) -> None:
        self._sd = sounddevice_backend(backend)
        self._spec = device
        self._device = resolve_device(device, "input", self._sd)
        self.name = f"mic:{device}"
        self.rate_hz = pick_rate(self._device, "input", SPEECH_RATE_HZ, self._sd)
        self.position_ms = 0.0
        self._muted = False
        self._closed = False
        self._stream: Any = None
        self._queue: asyncio.Queue[tuple[np.ndarray, float]] | None = None
        self._assembler = FrameAssembler(self.rate_hz)
        self._silent_until_s = 0.0
        self._clock = CaptureClock()
        self.frame_start_ms = 0.0
        """When the first sample of the last frame yielded was captured (events.now_ms clock)."""
        self._ever_opened = False

    def available(self) -> bool:
        """True when the mic can be opened now (after it vanished: it is plugged back in)."""
        if self._stream is not None:
            return True
        rescan_devices(self._sd)
        try:
            self._find_device()
        except DeviceError:
            return False
        return True

    def _find_device(self) -> None:
        """Look the device up again by what was asked for (a replugged USB mic may get a new index)."""
        device = resolve_device(self._spec, "input", self._sd)
        rate_hz = pick_rate(device, "input", SPEECH_RATE_HZ, self._sd)
        if rate_hz != self.rate_hz:
            self._assembler = FrameAssembler(rate_hz)
        self._device, self.rate_hz = device, rate_hz

    def _lost(self) -> DeviceError:
        """Release a stream that stopped delivering, so the next frames() opens the device afresh."""
        with contextlib.suppress(Exception):
            self._stream.stop()
            self._stream.close()
        self._stream, self._queue = None, None
        self._assembler, self._clock = FrameAssembler(self.rate_hz), CaptureClock()
        return DeviceError(f"{self.name}: the microphone stopped delivering audio (unplugged?)")

    def _start(self) -> None:
        """Open the input stream; the callback hands blocks to the event loop."""
        sd = self._sd
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue[tuple[np.ndarray, float]] = asyncio.Queue(self.QUEUE_FRAMES)
        self._queue = queue
        block = self.rate_hz * FRAME_MS // 1000

        def callback(indata: np.ndarray, frames: int, stamp: Any, _status: Any) -> None:
            captured_ms = device_time_ms(stamp, "inputBufferAdcTime", -1000.0 * frames / self.rate_hz)
            loop.call_soon_threadsafe(self._push, queue, indata[:, 0].copy(), captured_ms)

        try:
            self._stream = sd.InputStream(device=self._device, samplerate=self.rate_hz, channels=1,
                                          dtype="int16", blocksize=block, callback=callback)
            self._stream.start()
        except sd.PortAudioError as exc:
            raise DeviceError(f"{self.name}: cannot open the microphone ({exc})") from None

    def _push(self, queue: asyncio.Queue[tuple[np.ndarray, float]], block: np.ndarray, captured_ms: float) -> None:
        """Resample a device block to 16 kHz and queue whole frames with their capture times (drop the oldest when full)."""
        if queue is not self._queue:
            return  # a late block from a stream that was lost
        deaf = self._muted or time.monotonic() < self._silent_until_s
        first_ms = self._clock.block(captured_ms, len(block) * 1000.0 / self.rate_hz)
        for frame in self._assembler.push(block):
            if queue.full():
                queue.get_nowait()
            queue.put_nowait((_silence_frame() if deaf else frame, first_ms))
            first_ms = self._clock.frame_taken()

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """Frames as the device delivers them; DeviceError when it stops delivering."""
        if self._stream is None:
            if self._ever_opened:  # it was lost: it may be back under another index
                self._find_device()
            self._start()
        self._ever_opened = True
        queue = self._queue
        assert queue is not None
        while not self._closed:
            try:  # asyncio.timeout, not wait_for: 3.11's wait_for swallows a cancel that lands as a frame arrives
                async with asyncio.timeout(self.LOST_AFTER_S):
                    frame, self.frame_start_ms = await queue.get()
            except TimeoutError:
                raise self._lost() from None
            self.position_ms += FRAME_MS
            yield _silence_frame() if self._muted else frame

    def mute(self, muted: bool) -> None:
        """While muted, and UNMUTE_TAIL_MS after, captured frames are silence."""
        if self._muted and not muted:
            self._silent_until_s = time.monotonic() + self.UNMUTE_TAIL_MS / 1000
        self._muted = muted

    def close(self) -> None:
        """Stop and release the device."""
        self._closed = True
        if self._stream is not None:
            self._stream.stop()
            self._stream.close()
            self._stream = None
