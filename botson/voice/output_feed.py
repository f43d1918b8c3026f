"""What one open output stream plays: queued playbacks back to back, silence between them, a fade on stop.

The speaker's output callback asks the feed to fill each device block (`fill`); the event
loop queues playbacks (`add`) and stops them (`stop`, a barge-in). Each playback counts
the samples it sent at full level (`sent`): what the person heard of it, up to the fade.
`fill` returns what happened in the block (a playback's first sample, its end, its stop)
with the sample offset in the block, so the speaker can time each on the device's clock.
Thread-safe: the callback runs in the audio thread.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


def fade_out(samples: np.ndarray) -> np.ndarray:
    """The samples ramped linearly down to silence (the tail of a stopped playback)."""
    ramp = np.linspace(1.0, 0.0, num=len(samples), endpoint=False) if len(samples) else np.zeros(0)
    return (samples.astype(np.float32) * ramp).astype(np.int16)


@dataclass(eq=False)
class Playback:
    """One queued sound at the stream's rate, and how far it went out."""

    samples: np.ndarray
    on_start: Callable[[], None] | None = None
    token: Any = None
    """The caller's handle for the outcome (the speaker's future)."""
    sent: int = 0
    """Samples sent to the device at full level (the fade after a stop not counted)."""
    started: bool = False


@dataclass(frozen=True)
class FeedEvent:
    """Something that happened in one block: 'started', 'done' or 'stopped', at a sample offset in the block."""

    kind: str
    playback: Playback
    offset: int


class OutputFeed:
    """The queue an output callback drains; silence when it is empty; closed once the stream ends."""

    def __init__(self, rate_hz: int, fade_ms: int) -> None:
        self.rate_hz = rate_hz
        self.fade_samples = rate_hz * fade_ms // 1000
        self._queue: deque[Playback] = deque()
        self._lock = threading.Lock()
        self._stopping = False
        self.closed = False
        self.retired = False
        """The speaker closed the stream on purpose (not a device gone): its unfinished playbacks were stopped."""
        self.idle_samples = 0
        """Samples of silence sent since the last playback ended (the speaker closes a long-idle stream)."""

    def add(self, playback: Playback) -> bool:
        """Queue a playback after the others; False if the stream has ended (open a new one)."""
        with self._lock:
            if self.closed:
                return False
            self._queue.append(playback)
            return True

    def stop(self) -> None:
        """Fade out what is playing in the next block and drop what is queued (nothing playing: nothing happens)."""
        with self._lock:
            self._stopping = bool(self._queue)

    def cancel(self, playback: Playback) -> None:
        """The caller gave up on a playback: fade it out if it is playing, else take it off the queue."""
        with self._lock:
            if self._queue and self._queue[0] is playback and playback.started:
                self._stopping = True
            elif playback in self._queue:
                self._queue.remove(playback)

    def close(self) -> list[Playback]:
        """The stream ended: no more playbacks; the unfinished ones, to be told."""
        with self._lock:
            self.closed = True
            left, self._queue = list(self._queue), deque()
            return left

    def close_if_idle(self, idle_samples: int) -> bool:
        """Close the feed if nothing is queued and it has been silent this long; True if it closed."""
        with self._lock:
            if self._queue or self.idle_samples < idle_samples:
                return False
            self.closed = True
            return True

    def fill(self, out: np.ndarray) -> list[FeedEvent]:
        """Write the next len(out) samples (int16, 1-D) into out; what started, ended or was stopped in them."""
        out[:] = 0
        events: list[FeedEvent] = []
        with self._lock:
            if self._stopping:
                self._stopping = False
                return self._fade(out, events)
            at = 0
            while at < len(out) and self._queue:
                playback = self._queue[0]
                if not playback.started:
                    playback.started = True
                    events.append(FeedEvent("started", playback, at))
                count = min(len(out) - at, len(playback.samples) - playback.sent)
                out[at : at + count] = playback.samples[playback.sent : playback.sent + count]
                playback.sent += count
                at += count
                if playback.sent >= len(playback.samples):
                    events.append(FeedEvent("done", self._queue.popleft(), at))
            self.idle_samples = 0 if self._queue else self.idle_samples + len(out) - at
        return events

    def _fade(self, out: np.ndarray, events: list[FeedEvent]) -> list[FeedEvent]:
        """A stop: the playing sound fades over the block's first fade_samples, then silence (caller holds the lock)."""
        playback = self._queue[0]
        tail = fade_out(playback.samples[playback.sent : playback.sent + min(len(out), self.fade_samples)])
        out[: len(tail)] = tail
        for stopped in self._queue:
            events.append(FeedEvent("stopped", stopped, len(tail)))
        self._queue.clear()
        self.idle_samples = len(out) - len(tail)
        return events
