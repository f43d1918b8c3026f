"""What the robot was playing, on the microphone's clock: the echo canceller's far-end reference.

The speaker's output callback writes each block as it goes to the device, stamped with
the time its first sample reaches the device (`write`). The echo stage reads, for each
microphone frame, what was playing over the same stretch of time (`read`): silence where
nothing played. Both sides use one clock in milliseconds: events.now_ms for live
devices, the file's own position for recordings (`botson listen --reference`).
"""

from __future__ import annotations

import bisect
import threading
from collections import deque

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio

KEEP_MS = 4000
"""How much of the past the reference keeps, milliseconds (far more than any room's echo)."""
RESAMPLE_QUALITY = "QQ"
"""soxr's quick (cubic) quality: one 16 kHz sample out per sample's worth in, at once. Its HQ stream holds
output back and releases it in bursts (0, 0, 538, 540, 0, 540... samples for 20 ms blocks at 22.05 kHz,
31-65 ms behind): the echo stage then read silence where the robot had played (its echo went
uncancelled: the self-interruptions seen with a 22.05 kHz speaker), and a run that fell more than
RESYNC_MS behind its stamps was re-placed, shifting the reference against the echo."""
RESYNC_MS = 40
"""A block stamped further than this from where its playback's last block ended starts a new run."""
SAMPLES_PER_MS = SPEECH_RATE_HZ // 1000
IDLE_AFTER_MS = 200
"""A speaker whose written output has been silent this long is idle: a late block then holds no echo (the
speaker keeps one stream open and writes its silence too; a stalled callback there is not a late reference)."""


class EchoReference:
    """A timeline of the robot's output at 16 kHz, written by the speaker, read by the echo stage.

    Thread-safe: the speaker's callback thread writes while the event loop reads."""

    def __init__(self) -> None:
        self._starts: deque[int] = deque()
        self._chunks: deque[np.ndarray] = deque()
        self._lock = threading.Lock()
        self._resamplers: dict[int, object] = {}
        self._run_end: int | None = None
        self.written_until_ms = float("-inf")
        """Clock time where the latest written audio ends, milliseconds."""
        self.sounding_until_ms = float("-inf")
        """Clock time where the latest written non-silent sample ends, milliseconds."""

    def write(self, samples: np.ndarray, rate_hz: int, at_ms: float) -> None:
        """Record one block of int16 output at rate_hz whose first sample reaches the device at at_ms."""
        block = self._to_speech_rate(samples.astype(np.int16), rate_hz)
        start = round(at_ms * SAMPLES_PER_MS)
        if self._run_end is not None and abs(start - self._run_end) <= RESYNC_MS * SAMPLES_PER_MS:
            start = self._run_end  # contiguous with the last block: no jitter gaps or overlaps
        with self._lock:
            self._starts.append(start)
            self._chunks.append(block)
            self._run_end = start + len(block)
            self.written_until_ms = max(self.written_until_ms, self._run_end / SAMPLES_PER_MS)
            loud = np.flatnonzero(block)
            if len(loud):
                self.sounding_until_ms = max(self.sounding_until_ms, (start + int(loud[-1]) + 1) / SAMPLES_PER_MS)
            self._forget_before(self._run_end - KEEP_MS * SAMPLES_PER_MS)

    def write_audio(self, audio: Audio, at_ms: float) -> None:
        """Record a whole recording that started at at_ms (a file's reference)."""
        self.end_run()
        self.write(audio.resampled(SPEECH_RATE_HZ).samples, SPEECH_RATE_HZ, at_ms)
        self.end_run()

    def end_run(self) -> None:
        """The current playback ended: the next block is placed by its own stamp."""
        self._run_end = None
        self._resamplers.clear()

    def read(self, start_ms: float, count: int) -> np.ndarray:
        """count samples at 16 kHz of what played from start_ms on; zeros where nothing did."""
        out = np.zeros(count, np.int16)
        first = round(start_ms * SAMPLES_PER_MS)
        with self._lock:
            starts, chunks = list(self._starts), list(self._chunks)
        index = max(0, bisect.bisect_right(starts, first) - 1)
        for begin, chunk in zip(starts[index:], chunks[index:], strict=True):
            if begin >= first + count:
                break
            lo, hi = max(begin, first), min(begin + len(chunk), first + count)
            if lo < hi:
                out[lo - first : hi - first] = chunk[lo - begin : hi - begin]
        return out

    def late_by_ms(self, until_ms: float) -> float:
        """While a playback runs, how far its written audio ends before until_ms (0 when ahead or idle)."""
        if self._run_end is None or self.sounding_until_ms < self.written_until_ms - IDLE_AFTER_MS:
            return 0.0
        return max(0.0, until_ms - self.written_until_ms)

    def playing_near(self, at_ms: float, window_ms: float = 500.0) -> bool:
        """True if anything was written within window_ms before at_ms (the robot is speaking)."""
        return self.written_until_ms >= at_ms - window_ms

    def _to_speech_rate(self, block: np.ndarray, rate_hz: int) -> np.ndarray:
        """The block at 16 kHz, at once (one streaming resampler per input rate, so blocks join smoothly)."""
        if rate_hz == SPEECH_RATE_HZ:
            return block
        import soxr

        if rate_hz not in self._resamplers:
            self._resamplers[rate_hz] = soxr.ResampleStream(rate_hz, SPEECH_RATE_HZ, 1, dtype="int16",
                                                            quality=RESAMPLE_QUALITY)
        resampler = self._resamplers[rate_hz]
        return np.asarray(resampler.resample_chunk(block), np.int16)  # type: ignore[attr-defined]

    def _forget_before(self, sample: int) -> None:
        """Drop chunks that end before the given sample index (caller holds the lock)."""
        while self._starts and self._starts[0] + len(self._chunks[0]) < sample:
            self._starts.popleft()
            self._chunks.popleft()
