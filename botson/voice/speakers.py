"""Speakers: a recording one (tests, WAV output, honest timing) and a real one through sounddevice."""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import Audio, write_wav
from botson.config import VoiceConfig
from botson.errors import DeviceError
from botson.voice.base import Speaker

STEP_MS = 20
"""Granularity of playback pacing and of stop(), milliseconds."""
KEEP_PLAYBACKS = 100
"""Playbacks a recording speaker keeps (the newest): `botson sim` and `chat` run for hours on one."""
FADE_MS = 20
"""A stopped playback fades out over this long instead of clicking, milliseconds."""


def fade_out(samples: np.ndarray) -> np.ndarray:
    """The samples ramped linearly down to silence (the tail of a stopped playback)."""
    ramp = np.linspace(1.0, 0.0, num=len(samples), endpoint=False) if len(samples) else np.zeros(0)
    return (samples.astype(np.float32) * ramp).astype(np.int16)


def with_fade(audio: Audio, played: int) -> Audio:
    """What a playback stopped after `played` samples sent out: those samples, then FADE_MS faded."""
    fade = audio.sample_rate_hz * FADE_MS // 1000
    tail = fade_out(audio.samples[played : played + fade])
    return Audio(np.concatenate([audio.samples[:played], tail]), audio.sample_rate_hz)


class RecordingSpeaker:
    """Captures what is played (up to a stop; the newest `keep` playbacks), paced in real time when realtime=True."""

    name = "recording"

    def __init__(self, realtime: bool = True, keep: int = KEEP_PLAYBACKS) -> None:
        self.realtime = realtime
        self._played: deque[Audio] = deque(maxlen=keep)
        self._stop: asyncio.Event | None = None
        self.starts_ms: deque[float] = deque(maxlen=keep)
        """Monotonic time at which each of the newest playbacks' first sample went out."""
        self.stops_ms: deque[float] = deque(maxlen=keep)
        """Monotonic time at which each of the newest stopped playbacks' sound ended (its fade included)."""
        self.played_s = 0.0
        """How much of the last playback went out before it ended or was stopped, seconds."""

    async def play(self, audio: Audio, on_start: Callable[[], None] | None = None) -> bool:
        """'Play' the audio: on_start at the first sample; True if it ran to the end.

        A stopped playback records what went out and a FADE_MS fade-out, as a real speaker plays it."""
        from botson.events import now_ms

        stop = self._stop = asyncio.Event()
        if not len(audio.samples):
            return True
        self.starts_ms.append(now_ms())
        if on_start:
            on_start()
        played = len(audio.samples)
        if self.realtime:
            played = await _paced(audio, stop)
        else:
            await asyncio.sleep(0)
        self.played_s = played / audio.sample_rate_hz
        if stop.is_set():
            self._played.append(with_fade(audio, played))
            self.stops_ms.append(now_ms() + FADE_MS)
            return False
        self._played.append(Audio(audio.samples[:played], audio.sample_rate_hz))
        return True

    def stop(self) -> None:
        """Stop the current playback at the next step."""
        if self._stop is not None:
            self._stop.set()

    def played(self) -> list[Audio]:
        """Every playback so far, cut where it was stopped."""
        return list(self._played)

    def save(self, path: str | Path) -> Path:
        """Write everything played, end to end, to one WAV file."""
        if not self._played:
            return write_wav(path, Audio.silence(0))
        rate = self._played[0].sample_rate_hz
        return write_wav(path, Audio.concat([a.resampled(rate) for a in self._played]))

    def close(self) -> None:
        """Nothing to release."""


async def _paced(audio: Audio, stop: asyncio.Event) -> int:
    """Wait out the audio's length in STEP_MS steps; the samples played before stop was set."""
    step = max(1, audio.sample_rate_hz * STEP_MS // 1000)
    played = 0
    start_s = asyncio.get_running_loop().time()
    while played < len(audio.samples) and not stop.is_set():
        played = min(len(audio.samples), played + step)
        await _sleep_until(start_s + played / audio.sample_rate_hz, stop)
    return played


async def _sleep_until(due_s: float, stop: asyncio.Event) -> None:
    """Sleep until the loop time due_s or until stop is set."""
    delay_s = due_s - asyncio.get_running_loop().time()
    if delay_s > 0:
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.wait(), timeout=delay_s)


class SoundDeviceSpeaker:
    """Plays through a sounddevice output stream; stop() ends playback within one block."""

    def __init__(self, device: str | int = "default", backend: Any = None, reference: Any = None) -> None:
        from botson.devices import resolve_device, sounddevice_backend

        self._sd = sounddevice_backend(backend)
        self._spec = device
        self._device = resolve_device(device, "output", self._sd)
        self.name = f"speaker:{device}"
        self._stop = threading.Event()
        self._cursor = {"at": 0}
        """Samples the output callback has sent to the device in the current playback."""
        self.played_s = 0.0
        """How much of the last playback went out before it ended or was stopped, seconds."""
        self.reference = reference
        """An ears.echo_reference.EchoReference that gets each block as it goes to the device, or None."""

    async def play(self, audio: Audio, on_start: Callable[[], None] | None = None) -> bool:
        """Play to the end or until stop(); on_start fires when the first block goes to the device.

        A device that vanishes mid-playback raises DeviceError (the caller reports it and goes on)."""
        if not len(audio.samples):
            return True
        from botson.devices import pick_rate, resolve_device

        # found again by name each time: PortAudio renumbers its devices when it lists them again (a mic replugged)
        self._device = resolve_device(self._spec, "output", self._sd)
        rate = pick_rate(self._device, "output", audio.sample_rate_hz, self._sd)
        samples = audio.resampled(rate).samples
        self._stop.clear()
        loop = asyncio.get_running_loop()
        done: asyncio.Future[str] = loop.create_future()
        stream = self._open(samples, rate, loop, done, on_start)
        try:
            outcome = await asyncio.wait_for(done, timeout=len(samples) / rate + 5.0)
        except TimeoutError:
            outcome = "lost"
        finally:
            await asyncio.to_thread(_close_quietly, stream)
            if self.reference is not None:
                self.reference.end_run()
        self.played_s = min(len(samples), self._cursor["at"]) / rate
        if outcome == "lost":
            raise DeviceError(f"{self.name}: the device went away mid-playback")
        return outcome == "done"

    def _open(self, samples: np.ndarray, rate: int, loop: asyncio.AbstractEventLoop,
              done: asyncio.Future[str], on_start: Callable[[], None] | None) -> Any:
        """Start an output stream whose callback feeds samples; done gets 'done', 'stopped' or 'lost'."""
        sd = self._sd
        cursor = self._cursor = {"at": 0}
        fade = rate * FADE_MS // 1000

        def finish(outcome: str) -> None:
            if not done.done():
                done.set_result(outcome)

        def callback(outdata: np.ndarray, frames: int, stamp: Any, _status: Any) -> None:
            at = cursor["at"]
            if at == 0 and on_start:
                loop.call_soon_threadsafe(on_start)
            stopping = self._stop.is_set()
            chunk = fade_out(samples[at : at + min(frames, fade)]) if stopping else samples[at : at + frames]
            outdata[: len(chunk), 0] = chunk
            outdata[len(chunk) :, 0] = 0
            if self.reference is not None:
                from botson.ears.sources import device_time_ms

                self.reference.write(outdata[:, 0], rate, device_time_ms(stamp, "outputBufferDacTime", 0.0))
            cursor["at"] = at + (0 if stopping else frames)
            if stopping or cursor["at"] >= len(samples):
                loop.call_soon_threadsafe(finish, "stopped" if stopping else "done")
                raise sd.CallbackStop

        try:
            stream = sd.OutputStream(device=self._device, samplerate=rate, channels=1, dtype="int16",
                                     blocksize=rate * STEP_MS // 1000, callback=callback,
                                     finished_callback=lambda: loop.call_soon_threadsafe(finish, "lost"))
            stream.start()
        except sd.PortAudioError as exc:
            raise DeviceError(f"{self.name}: cannot play at {rate} Hz ({exc})") from None
        return stream

    def stop(self) -> None:
        """Stop the current playback (barge-in): the next block fades out, then silence."""
        self._stop.set()

    def close(self) -> None:
        """Stop anything playing."""
        self._stop.set()


def _close_quietly(stream: Any) -> None:
    """Close a stream even if its device has vanished."""
    with contextlib.suppress(Exception):
        stream.stop()
        stream.close()


def make_speaker(config: VoiceConfig, out_wav: str | None = None, reference: Any = None) -> Speaker:
    """The speaker named by voice.speaker; 'none' or a WAV path records instead of playing.

    reference: an ears.echo_reference.EchoReference the device's output is written to (echo cancelling)."""
    if out_wav or config.speaker in ("none", "record"):
        return RecordingSpeaker(realtime=True)
    return SoundDeviceSpeaker(config.speaker, reference=reference)
