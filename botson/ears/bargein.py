"""Barge-in: while the robot speaks, has the person started talking to it?

A burst opens at a frame the voice detector calls speech and closes after a gap of
MAX_GAP_MS. The person has cut in once the burst holds min_speech_ms of voiced frames,
at least PITCHED_SHARE of that pitched (a clear peak of the normalised autocorrelation
between 60 and 400 Hz: vowels have one; a cough, a door, a chair, hiss do not): a
short noise never adds up to that, and an unpitched one never counts. Feed it the echo-cancelled mic (Hearing.source when
Hearing.full_duplex), so the robot's own voice is gone before it looks; given the raw
mic frame as well, a frame the canceller cut by more than ECHO_CUT_DB is taken for
echo (the canceller's residue, while it adapts, can look like faint speech), and a
frame quieter than MIN_LEVEL_DB is never the person.

How the turn loop uses it::

    detector = BargeInDetector(make_vad(config.ears), config.ears.barge_in_min_speech_ms)
    watch = asyncio.create_task(detector.watch(hearing.source, bus.emit, turn))
    ...speak the reply; when it ends: detector.stop(); await watch (it returns None)...
    barged = await watch            # a BargeIn event, already emitted on the bus
    if barged:
        # fade the voice, body to rest, keep what was said; then hear the whole utterance,
        # its first syllables included (the detector kept them, with a pre-roll):
        utterance = await hearing.endpointer.listen(detector.replay(hearing.source), bus.emit, turn)

Frame by frame (tests, the duplex evaluation): `push(frame)` returns the BargeIn once;
`reset()` starts over for the next reply. Positions are the source's audio milliseconds.
"""

from __future__ import annotations

from collections import deque
from collections.abc import AsyncIterator, Callable

import numpy as np

from botson.audio import SPEECH_RATE_HZ
from botson.ears.base import FRAME_MS, AudioSource
from botson.ears.vad import VoiceDetector, frame_level_db
from botson.events import BargeIn, Event

MAX_GAP_MS = 200
"""Unvoiced time inside one burst of speech (between syllables); a longer gap starts over, milliseconds."""
PITCHED_SHARE = 0.4
"""Part of the voiced time that must be pitched before a burst counts as speech."""
PITCH_MIN_CORRELATION = 0.45
"""Normalised autocorrelation at the pitch lag above which a frame is pitched (voiced speech)."""
PRE_ROLL_MS = 300
"""Audio kept before the onset, so replay() gives the endpointer the first syllable."""
LOWEST_PITCH_HZ, HIGHEST_PITCH_HZ = 60, 400
ECHO_CUT_DB = 12.0
"""A frame the canceller made this much quieter was (mostly) the robot's echo, dB."""
MIN_LEVEL_DB = -50.0
"""Quieter frames are never the person talking to the robot, dBFS."""


def pitch_strength(window: np.ndarray) -> float:
    """The highest normalised autocorrelation at a lag of one pitch period (0: noise, 1: a pure tone)."""
    x = window.astype(np.float64) - float(np.mean(window))
    energy = float(np.dot(x, x))
    if energy <= 1e-6 * len(x):
        return 0.0
    spectrum = np.fft.rfft(x, 2 * len(x))
    auto = np.fft.irfft(spectrum * np.conj(spectrum))[: len(x)]
    lo, hi = SPEECH_RATE_HZ // HIGHEST_PITCH_HZ, SPEECH_RATE_HZ // LOWEST_PITCH_HZ
    overlap = len(x) - np.arange(lo, hi)
    # unbiased: each lag's sum over its overlap, against the energy over the same length
    return float(np.max(auto[lo:hi] / (energy * overlap / len(x))))


class BargeInDetector:
    """Reports the person starting to talk over the robot: BargeIn once per reply (see the module doc)."""

    def __init__(self, vad: VoiceDetector, min_speech_ms: int = 250) -> None:
        self.vad = vad
        self.min_speech_ms = min_speech_ms
        self._stopped = False
        self.reset()

    def reset(self, position_ms: float = 0.0) -> None:
        """Start over (a new reply): nothing heard yet; audio positions count from position_ms."""
        self.position_ms = position_ms
        self._previous = np.zeros(0, np.int16)
        self._onset_ms: float | None = None
        self._speech_ms = 0.0
        self._pitched_ms = 0.0
        self._gap_ms = 0.0
        self._kept: deque[np.ndarray] = deque(maxlen=PRE_ROLL_MS // FRAME_MS)
        self._burst: list[np.ndarray] = []
        self.detected: BargeIn | None = None

    def classify(self, frame: np.ndarray, raw: np.ndarray | None = None) -> tuple[bool, bool]:
        """(voiced, pitched): loud enough, not what the canceller cut away, speech to the VAD; and pitched."""
        window = np.concatenate([self._previous, frame])
        self._previous = frame
        level = frame_level_db(frame)
        voiced = self.vad.is_speech(frame)  # always asked: the VAD keeps its noise floor up to date
        if level < MIN_LEVEL_DB or (raw is not None and level < frame_level_db(raw) - ECHO_CUT_DB):
            return False, False
        return voiced, voiced and pitch_strength(window) >= PITCH_MIN_CORRELATION

    def push(self, frame: np.ndarray, turn: int = 0, raw: np.ndarray | None = None) -> BargeIn | None:
        """One FRAME_MS frame of the echo-cancelled mic (raw: the same frame before the canceller);
        the BargeIn the first time the person cuts in."""
        start_ms = self.position_ms
        self.position_ms += FRAME_MS
        if self.detected is not None:
            self._burst.append(frame)
            return None
        voiced, pitched = self.classify(frame, raw)
        if voiced:
            self._count_speech(start_ms, pitched)
        elif self._onset_ms is not None:
            self._gap_ms += FRAME_MS
            if self._gap_ms > MAX_GAP_MS:
                self._give_up()
        if self._onset_ms is None:
            self._kept.append(frame)
            return None
        self._burst.append(frame)
        if self._speech_ms >= self.min_speech_ms and self._pitched_ms >= PITCHED_SHARE * self._speech_ms:
            self.detected = BargeIn(turn=turn, audio_ms=self._onset_ms, detected_audio_ms=self.position_ms,
                                    speech_ms=self._speech_ms)
            return self.detected
        return None

    def _count_speech(self, start_ms: float, pitched: bool) -> None:
        """A voiced frame: it opens a burst or adds to the open one."""
        if self._onset_ms is None:
            self._onset_ms = start_ms
        self._speech_ms += FRAME_MS
        self._pitched_ms += FRAME_MS if pitched else 0.0
        self._gap_ms = 0.0

    def _give_up(self) -> None:
        """The burst was a noise: back to waiting (its frames become the pre-roll)."""
        self._kept.extend(self._burst)
        self._burst.clear()
        self._onset_ms, self._speech_ms, self._pitched_ms, self._gap_ms = None, 0.0, 0.0, 0.0

    async def watch(self, source: AudioSource, emit: Callable[[Event], object], turn: int = 0) -> BargeIn | None:
        """Read the source until the person cuts in (BargeIn, emitted), stop(), or its end (None)."""
        self._stopped = False
        self.reset(float(getattr(source, "position_ms", 0.0)))
        frames = source.frames()
        try:
            async for frame in frames:
                if self._stopped:
                    return None
                event = self.push(frame, turn, getattr(source, "last_input", None))
                if event is not None:
                    emit(event)
                    return event
        finally:
            aclose = getattr(frames, "aclose", None)
            if aclose is not None:
                await aclose()
        return None

    def stop(self) -> None:
        """The reply ended: watch() returns None at the next frame."""
        self._stopped = True

    def heard_frames(self) -> list[np.ndarray]:
        """The pre-roll and every frame since the onset (the person's words so far)."""
        return [*self._kept, *self._burst]

    def replay(self, source: AudioSource) -> ReplayedSource:
        """The source with the frames heard since the pre-roll put back in front (for the endpointer)."""
        return ReplayedSource(self.heard_frames(), source)


class ReplayedSource:
    """An AudioSource that yields some frames already read, then the source's own."""

    def __init__(self, frames: list[np.ndarray], source: AudioSource) -> None:
        self.inner = source
        self.name = source.name
        self._pending: deque[np.ndarray] = deque(frames)

    @property
    def position_ms(self) -> float:
        """The source's position, less the frames still to replay."""
        return float(getattr(self.inner, "position_ms", 0.0)) - FRAME_MS * len(self._pending)

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The replayed frames, then the source's."""
        while self._pending:
            yield self._pending.popleft()
        async for frame in self.inner.frames():
            yield frame

    def mute(self, muted: bool) -> None:
        """Mute the source."""
        self.inner.mute(muted)

    def close(self) -> None:
        """Close the source."""
        self.inner.close()
