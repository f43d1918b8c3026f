"""Speakers: a recording one (tests, WAV output, honest timing) and a real one through sounddevice."""

from __future__ import annotations

import asyncio
import contextlib
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import Audio, write_wav
from botson.config import VoiceConfig
from botson.errors import DeviceError
from botson.voice.base import Speaker
from botson.voice.output_feed import FeedEvent, OutputFeed, Playback, fade_out

STEP_MS = 20
"""Granularity of playback pacing and of stop(), milliseconds."""
KEEP_PLAYBACKS = 100
"""Playbacks a recording speaker keeps (the newest): `botson sim` and `chat` run for hours on one."""
FADE_MS = 20
"""A stopped playback fades out over this long instead of clicking, milliseconds."""
IDLE_CLOSE_S = 30.0
"""A sound-device speaker closes its output stream after this long with nothing to play (the conversation is
over), seconds; the next playback opens a new one."""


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
    """Plays through one sounddevice output stream kept open for the conversation (silence between replies).

    Each play() queues its audio on the open stream (OutputFeed); the callback sends the
    queue back to back and silence when it is empty, at PortAudio's low latency. The echo
    reference gets every block, silence included, on the output callback's own timeline, so
    its offset against the echo is fixed for as long as the stream stays open: a linear
    canceller (speex) keeps its alignment from reply to reply. The stream closes after
    IDLE_CLOSE_S of silence (the conversation is over) and when the device vanishes."""

    def __init__(self, device: str | int = "default", backend: Any = None, reference: Any = None,
                 idle_close_s: float = IDLE_CLOSE_S) -> None:
        from botson.devices import resolve_device, sounddevice_backend

        self._sd = sounddevice_backend(backend)
        self._spec = device
        self._device = resolve_device(device, "output", self._sd)
        self.name = f"speaker:{device}"
        self.idle_close_s = idle_close_s
        self._stream: Any = None
        self._feed: OutputFeed | None = None
        self.streams_opened = 0
        """Output streams opened so far (one per conversation, or after a device came back)."""
        self.played_s = 0.0
        """How much of the last playback went out before it ended or was stopped, seconds."""
        self.reference = reference
        """An ears.echo_reference.EchoReference that gets each block as it goes to the device, or None."""

    async def play(self, audio: Audio, on_start: Callable[[], None] | None = None) -> bool:
        """Play to the end or until stop(); on_start fires when the first sample reaches the device.

        A device that vanishes mid-playback raises DeviceError (the caller reports it and goes on)."""
        if not len(audio.samples):
            return True
        loop = asyncio.get_running_loop()
        done: asyncio.Future[str] = loop.create_future()
        feed = self._open_feed(audio.sample_rate_hz, loop)
        playback = Playback(audio.resampled(feed.rate_hz).samples, on_start, done)
        if not feed.add(playback):  # the stream ended (idle, or lost) just now: a new one
            self._forget_stream()
            feed = self._open_feed(audio.sample_rate_hz, loop)
            playback.samples = audio.resampled(feed.rate_hz).samples
            feed.add(playback)
        duration_s = len(playback.samples) / feed.rate_hz
        try:
            outcome = await asyncio.wait_for(done, timeout=duration_s + 5.0)
        except TimeoutError:
            outcome = "lost"
            self._forget_stream()
        except asyncio.CancelledError:
            feed.cancel(playback)  # a cancelled reply must not go on sounding
            raise
        self.played_s = min(len(playback.samples), playback.sent) / feed.rate_hz
        if outcome == "lost":
            raise DeviceError(f"{self.name}: the device went away mid-playback")
        return outcome == "done"

    @property
    def stream_open(self) -> bool:
        """True while an output stream is open (playing, or sending silence between replies)."""
        return self._feed is not None and not self._feed.closed

    def _open_feed(self, wanted_hz: int, loop: asyncio.AbstractEventLoop) -> OutputFeed:
        """The open stream's feed, opening the stream first if there is none."""
        if self._feed is not None and self.stream_open:
            return self._feed
        from botson.devices import pick_rate, resolve_device

        self._forget_stream()
        # found again by name each time: PortAudio renumbers its devices when it lists them again (a replug)
        self._device = resolve_device(self._spec, "output", self._sd)
        rate = pick_rate(self._device, "output", wanted_hz, self._sd)
        feed = OutputFeed(rate, FADE_MS)
        self._stream = self._start_stream(feed, loop)
        self._feed = feed
        self.streams_opened += 1
        return feed

    def _start_stream(self, feed: OutputFeed, loop: asyncio.AbstractEventLoop) -> Any:
        """Open and start a low-latency output stream whose callback drains the feed."""
        sd, rate = self._sd, feed.rate_hz
        idle_limit = round(self.idle_close_s * rate)
        if self.reference is not None:
            self.reference.end_run()  # a new stream: its first block is placed by its own stamp

        def callback(outdata: np.ndarray, frames: int, stamp: Any, _status: Any) -> None:
            events = feed.fill(outdata[:, 0])
            ahead_s = _dac_ahead_s(stamp)
            if self.reference is not None:
                from botson.ears.sources import device_time_ms

                self.reference.write(outdata[:, 0], rate, device_time_ms(stamp, "outputBufferDacTime", 0.0))
            for event in events:
                loop.call_soon_threadsafe(_at_device, loop, ahead_s + event.offset / rate, event)
            if feed.close_if_idle(idle_limit):
                raise sd.CallbackStop

        def finished() -> None:
            outcome = "stopped" if feed.retired else "lost"  # else the device went away with these still to play
            for playback in feed.close():
                loop.call_soon_threadsafe(_settle, playback.token, outcome)

        try:
            stream = sd.OutputStream(device=self._device, samplerate=rate, channels=1, dtype="int16",
                                     blocksize=rate * STEP_MS // 1000, latency="low", callback=callback,
                                     finished_callback=finished)
            stream.start()
        except sd.PortAudioError as exc:
            raise DeviceError(f"{self.name}: cannot play at {rate} Hz ({exc})") from None
        return stream

    def _forget_stream(self) -> None:
        """Close the current stream (if any) and drop its feed."""
        stream, feed, self._stream, self._feed = self._stream, self._feed, None, None
        if feed is not None:
            feed.retired = True
        if stream is not None:
            _close_quietly(stream)

    def stop(self) -> None:
        """Stop the current playback (barge-in): the next block fades out, then silence; queued ones are dropped."""
        if self._feed is not None:
            self._feed.stop()

    def close(self) -> None:
        """Stop anything playing and close the stream."""
        self.stop()
        self._forget_stream()


def _dac_ahead_s(stamp: Any) -> float:
    """How far ahead of now the block's first sample reaches the device (PortAudio's stamps), seconds."""
    at_s, current_s = getattr(stamp, "outputBufferDacTime", 0.0), getattr(stamp, "currentTime", 0.0)
    return max(0.0, float(at_s) - float(current_s)) if at_s and current_s else 0.0


def _at_device(loop: asyncio.AbstractEventLoop, delay_s: float, event: FeedEvent) -> None:
    """On the event loop: act on a feed event when its sample reaches the device."""
    if event.kind == "started":
        if event.playback.on_start is not None:
            loop.call_later(delay_s, event.playback.on_start)
        return
    loop.call_later(delay_s, _settle, event.playback.token, event.kind)


def _settle(done: asyncio.Future[str], outcome: str) -> None:
    """Resolve a playback's future once."""
    if not done.done():
        done.set_result(outcome)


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
