"""Barge-in: while the robot speaks, has the person started talking to it?

One detector, used by the full-duplex turn loop, the ears tests and `botson eval duplex`.
A burst opens at a frame the voice detector calls speech and closes after a gap of
MAX_GAP_MS. Once the burst holds pause_after_ms of voiced frames the robot's voice should
fade out (PAUSE: the person is not talked over while the detector makes up its mind);
at min_speech_ms it is a barge-in (BARGE_IN), provided at least PITCHED_SHARE of it was
pitched (a clear autocorrelation peak between 60 and 400 Hz: vowels have one; a cough,
a door, a chair, hiss do not). A burst that closes before that was a noise (RESUME if
the voice had paused: it goes on where it stopped); if it was pitched, the next burst
within REJOIN_MS carries on from it (a first word and a comma: "Wait, ...").

Feed it the echo-cancelled mic: the robot's own voice is gone before it looks. Given
the raw mic frame as well (the source's `last_input`), a frame the canceller cut by more
than ECHO_CUT_DB is taken for echo, and a frame quieter than MIN_LEVEL_DB is never the
person. Given a linear canceller's output as well (the source's `last_linear`, with
ears.echo_cancel = "webrtc+speex"), a frame it hardly cut, loud, pitched and in the voice
band is the person even where WebRTC ducked them: the onset is not lost to WebRTC's
double-talk suppression. Positions are the source's audio milliseconds.

Frame by frame: `push(frame, raw)` returns PAUSE, RESUME, BARGE_IN or None; `reset()`
starts over for the next reply. Live: `await watch(source, pause, resume)` returns the
BargeIn (or None when the source ends or stop() was called). Either way `replay(source)`
gives the next listen the pre-roll and the burst, so the new utterance is heard whole.
"""

from __future__ import annotations

import contextlib
from collections import deque
from collections.abc import AsyncIterator, Callable
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ
from botson.ears.base import FRAME_MS, AudioSource
from botson.ears.vad import VoiceDetector, frame_level_db
from botson.events import BargeIn, now_ms

MAX_GAP_MS = 200
"""Unvoiced time inside one burst of speech (between syllables); a longer gap ends it, milliseconds."""
REJOIN_MS = 500
"""A pitched burst that ended too short ("Wait,") joins the next one if it starts within this, milliseconds."""
PAUSE_AFTER_MS = 60
"""Voiced, pitched audio over the robot's voice that fades the voice out, milliseconds."""
PITCHED_SHARE = 0.4
"""Part of the voiced time that must be pitched before a burst counts as speech."""
PITCH_MIN_CORRELATION = 0.45
"""Normalised autocorrelation at the pitch lag above which a frame is pitched (voiced speech)."""
PRE_ROLL_MS = 300
"""Audio kept before the onset, so replay() gives the endpointer the first syllable."""
LOWEST_PITCH_HZ, HIGHEST_PITCH_HZ = 60, 400
ECHO_CUT_DB = 24.0
"""A frame the canceller made this much quieter was (mostly) the robot's echo, dB (echo.RESIDUE_CUT_DB's reason)."""
MIN_LEVEL_DB = -50.0
"""Quieter frames are never the person talking to the robot, dBFS."""
DOUBLE_TALK_CUT_DB = 6.0
"""With a linear canceller beside WebRTC (the source's `last_linear`): a frame it cut by less than this, loud
and pitched, is the person talking over the robot even where WebRTC ducked them. Measured (`botson eval duplex
--ears-only`, 20 replies after convergence): 0.06-0.26 % of the echo's frames, 78-90 % of the person's first
300 ms at echo gain 1.0-0.5 (speex cuts the echo by 32-36 dB in the median)."""
REPLAY_UNGATED = True
"""replay() gives the canceller's output before its residue gate (ducked, not zeroed, where WebRTC ducked the
person's onset), so the recogniser gets the first syllable: measured with `botson eval duplex --ears-only`."""

VOICE_BAND_HZ = (250, 4000)
VOICE_BAND_SHARE = 0.3
"""The double-talk test also wants this share of the frame's energy in VOICE_BAND_HZ: a door's thud is pitched
(70 Hz) but has 2-4 % there; the person's voiced frames have 87-92 % in the median."""
DOUBLE_TALK = True
"""push() takes the linear canceller's frame into account (see DOUBLE_TALK_CUT_DB)."""

PAUSE, RESUME, BARGE_IN = "pause", "resume", "barge_in"
"""What push() tells the turn loop: fade the voice out, go on where it stopped, the reply is cut."""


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


def voice_band_share(window: np.ndarray) -> float:
    """The part of the window's energy between VOICE_BAND_HZ (0 for silence)."""
    power = np.abs(np.fft.rfft(window.astype(np.float64))) ** 2
    hz = np.fft.rfftfreq(len(window), 1.0 / SPEECH_RATE_HZ)
    total = float(power.sum())
    return float(power[(hz >= VOICE_BAND_HZ[0]) & (hz <= VOICE_BAND_HZ[1])].sum()) / total if total > 0 else 0.0


class BargeInDetector:
    """Reports the person starting to talk over the robot: BargeIn once per reply (see the module doc)."""

    def __init__(self, vad: VoiceDetector, min_speech_ms: int = 250, pause_after_ms: int = PAUSE_AFTER_MS,
                 pre_roll_ms: int = PRE_ROLL_MS) -> None:
        self.vad = vad
        self.min_speech_ms = min_speech_ms
        self.pause_after_ms = min(pause_after_ms, min_speech_ms)
        self.pre_roll_frames = max(1, pre_roll_ms // FRAME_MS)
        self.replay_ungated = REPLAY_UNGATED
        self.double_talk = DOUBLE_TALK
        self._stopped = False
        self.reset()

    def reset(self, position_ms: float = 0.0) -> None:
        """Start over (a new reply): nothing heard yet; audio positions count from position_ms."""
        self.position_ms = position_ms
        self._previous = self._previous_linear = np.zeros(0, np.int16)
        self._kept: deque[np.ndarray] = deque(maxlen=self.pre_roll_frames)
        self._burst: list[np.ndarray] = []
        self._held: tuple[float, float, float, float, float] | None = None
        """A short pitched burst that may go on: (onset_ms, onset_at_ms, speech_ms, pitched_ms, paused_at_ms)."""
        self._held_until_ms = 0.0
        self._close_burst()
        self.detected: BargeIn | None = None
        self.noises = 0
        """Bursts in this reply that turned out to be noise."""

    def _close_burst(self) -> None:
        """No burst open: waiting for the next voiced frame."""
        self._onset_ms: float | None = None
        self._speech_ms = self._pitched_ms = self._gap_ms = 0.0
        self.onset_at_ms = 0.0
        """Monotonic time at which the open burst's first frame was pushed, milliseconds."""
        self.paused_at_ms = 0.0
        """Monotonic time at which the open burst said PAUSE (0: it has not), milliseconds."""

    def classify(self, frame: np.ndarray, raw: np.ndarray | None = None,
                 linear: np.ndarray | None = None) -> tuple[bool, bool]:
        """(voiced, pitched): loud enough, not what the canceller cut away, speech to the VAD; and pitched. Or
        else, given the linear canceller's frame: loud, pitched and hardly cut by it (DOUBLE_TALK_CUT_DB)."""
        window = np.concatenate([self._previous, frame])
        linear_window = np.concatenate([self._previous_linear, linear]) if linear is not None else None
        self._previous, self._previous_linear = frame, linear if linear is not None else np.zeros(0, np.int16)
        level = frame_level_db(frame)
        voiced = self.vad.is_speech(frame)  # always asked: the VAD keeps its noise floor up to date
        if linear_window is not None and raw is not None and self._double_talk(linear_window, raw):
            return True, True
        if level < MIN_LEVEL_DB or (raw is not None and level < frame_level_db(raw) - ECHO_CUT_DB):
            return False, False
        return voiced, voiced and pitch_strength(window) >= PITCH_MIN_CORRELATION

    @staticmethod
    def _double_talk(linear_window: np.ndarray, raw: np.ndarray) -> bool:
        """The linear canceller's frame (the window's end) is loud, hardly cut from the mic's, and pitched."""
        level = frame_level_db(linear_window[-len(raw):])
        return (level >= MIN_LEVEL_DB and level > frame_level_db(raw) - DOUBLE_TALK_CUT_DB
                and voice_band_share(linear_window) >= VOICE_BAND_SHARE
                and pitch_strength(linear_window) >= PITCH_MIN_CORRELATION)

    def push(self, frame: np.ndarray, turn: int = 0, raw: np.ndarray | None = None,
             kept: np.ndarray | None = None, linear: np.ndarray | None = None) -> str | None:
        """One FRAME_MS frame of the echo-cancelled mic (raw: the same frame before the canceller; kept: the frame
        to keep for replay(), if not this one; linear: a linear canceller's output of it, for the double-talk
        test): PAUSE, RESUME, BARGE_IN (self.detected holds the event) or None."""
        start_ms = self.position_ms
        self.position_ms += FRAME_MS
        keep = frame if kept is None else kept
        if self.detected is not None:
            self._burst.append(keep)
            return None
        voiced, pitched = self.classify(frame, raw, linear if self.double_talk else None)
        if voiced:
            self._count_speech(start_ms, pitched)
        elif self._onset_ms is not None:
            self._gap_ms += FRAME_MS
            if self._gap_ms > MAX_GAP_MS:
                return self._noise(keep)
        if self._onset_ms is None:
            return self._wait(keep)
        self._burst.append(keep)
        return self._verdict(turn)

    def _wait(self, frame: np.ndarray) -> str | None:
        """A frame outside any burst: kept with a held burst, else pre-roll. A held burst too old to rejoin is
        dropped: RESUME if it had paused the voice (the voice stays paused while the words may go on)."""
        verdict = None
        if self._held is not None and self.position_ms > self._held_until_ms:
            verdict = RESUME if self._held[4] else None
            self._held = None
            self._kept.extend(self._burst)
            self._burst.clear()
        (self._burst if self._held is not None else self._kept).append(frame)
        return verdict

    def _verdict(self, turn: int) -> str | None:
        """PAUSE or BARGE_IN once the open burst holds enough pitched speech."""
        if self._pitched_ms < PITCHED_SHARE * self._speech_ms:
            return None
        if self._speech_ms >= self.min_speech_ms:
            assert self._onset_ms is not None
            self.detected = BargeIn(turn=turn, audio_ms=self._onset_ms, detected_audio_ms=self.position_ms,
                                    speech_ms=self._speech_ms)
            self.paused_at_ms = self.paused_at_ms or now_ms()
            return BARGE_IN
        if self._speech_ms >= self.pause_after_ms and not self.paused_at_ms:
            self.paused_at_ms = now_ms()
            return PAUSE
        return None

    def _count_speech(self, start_ms: float, pitched: bool) -> None:
        """A voiced frame: it opens a burst or adds to the open one."""
        if self._onset_ms is None and self._held is not None:
            (self._onset_ms, self.onset_at_ms, self._speech_ms, self._pitched_ms, self.paused_at_ms), self._held = \
                self._held, None
        elif self._onset_ms is None:
            self._onset_ms, self.onset_at_ms = start_ms, now_ms() - FRAME_MS
        self._speech_ms += FRAME_MS
        self._pitched_ms += FRAME_MS if pitched else 0.0
        self._gap_ms = 0.0

    def _noise(self, frame: np.ndarray) -> str | None:
        """The burst was too short: back to waiting. A pitched one is held for REJOIN_MS (its frames with it; a
        paused voice stays paused: "Wait, ..." goes on); an unpitched one was a noise (RESUME if it had paused;
        its last frames become the pre-roll)."""
        paused = bool(self.paused_at_ms)
        assert self._onset_ms is not None
        held = bool(self._pitched_ms and self._pitched_ms >= PITCHED_SHARE * self._speech_ms)
        if held:
            self._held = (self._onset_ms, self.onset_at_ms, self._speech_ms, self._pitched_ms, self.paused_at_ms)
            self._held_until_ms = self.position_ms + REJOIN_MS
            self._burst.append(frame)
        else:
            self._kept.extend([*self._burst, frame])
            self._burst.clear()
        self._close_burst()
        self.noises += 1
        return RESUME if paused and not held else None

    async def watch(self, source: AudioSource, pause: Callable[[], None] = lambda: None,
                    resume: Callable[[], None] = lambda: None, turn: int = 0) -> BargeIn | None:
        """Read the source until the person cuts in (the BargeIn), stop(), or its end (None);
        pause()/resume() the voice meanwhile."""
        self._stopped = False
        self.reset(float(getattr(source, "position_ms", 0.0)))
        async with contextlib.aclosing(source.frames()) as frames:  # type: ignore[type-var]
            async for frame in frames:
                if self._stopped:
                    return None
                verdict = self.push(frame, turn, getattr(source, "last_input", None), self.for_replay(source, frame),
                                    getattr(source, "last_linear", None))
                if verdict == PAUSE:
                    pause()
                elif verdict == RESUME:
                    resume()
                elif verdict == BARGE_IN:
                    return self.detected
        return None

    def for_replay(self, source: Any, frame: np.ndarray) -> np.ndarray:
        """What replay() keeps of a frame: the source's frame for the words when it has one (the words' canceller,
        or the canceller's output before its residue gate: the gate zeroes the person's onset where WebRTC
        ducked it; see REPLAY_UNGATED), else the frame."""
        ungated = getattr(source, "last_words", None) if self.replay_ungated else None
        return ungated if ungated is not None and len(ungated) == len(frame) else frame

    def stop(self) -> None:
        """The reply ended: watch() returns None at the next frame."""
        self._stopped = True

    def heard_frames(self) -> list[np.ndarray]:
        """The pre-roll and every frame since the onset (the person's words so far)."""
        return [*self._kept, *self._burst]

    def replay(self, source: AudioSource) -> ReplayedSource:
        """The source with the frames heard since the pre-roll put back in front (for the endpointer)."""
        return ReplayedSource(source, self.heard_frames())


class ReplayedSource:
    """An AudioSource that yields the last frames already read from a source again, then the source's own (its
    frames for the words where it has them: the robot's echo may still be dying away after a barge-in)."""

    def __init__(self, source: AudioSource, frames: list[np.ndarray]) -> None:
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
        async with contextlib.aclosing(self.inner.frames()) as frames:  # type: ignore[type-var]
            async for frame in frames:
                words = getattr(self.inner, "last_words", None)
                yield words if words is not None and len(words) == len(frame) else frame

    def mute(self, muted: bool) -> None:
        """Mute the source."""
        self.inner.mute(muted)

    def close(self) -> None:
        """Close the source."""
        self.inner.close()
