"""The echo canceller: one stage between the microphone and the voice detector.

It removes the robot's own voice, as it comes back through the room, from each mic
frame, given what the speaker was playing over the same stretch of time (an
EchoReference written by the speaker's output callback). Engines: `webrtc` (WebRTC's
audio processing through livekit: echo cancellation, noise suppression, high-pass
filter), `speex` (libspeexdsp's linear canceller, botson/ears/speex.py), `webrtc+speex`
(WebRTC for what the stage yields, speex for the words: `last_words`) and `none`.
Without an engine or a reference Botson stays half-duplex (the mic is muted while it
speaks), and says so once.
"""

from __future__ import annotations

import asyncio
import importlib.util
from collections import deque
from collections.abc import AsyncIterator, Callable
from typing import Any, Protocol

import numpy as np

from botson.audio import SPEECH_RATE_HZ
from botson.ears.base import FRAME_MS, AudioSource
from botson.ears.echo_reference import EchoReference
from botson.ears.speex import SpeexEchoCanceller, speex_available
from botson.ears.vad import frame_level_db
from botson.errors import ConfigError

ECHO_ENGINES = ("webrtc+speex", "webrtc", "speex", "none")
APM_FRAME_SAMPLES = SPEECH_RATE_HZ // 100
"""WebRTC's audio processing takes 10 ms frames."""
LATE_REFERENCE_MS = 60
"""A reference further behind the mic than this defeats WebRTC's canceller, milliseconds."""
WAIT_FOR_REFERENCE_MS = 40
"""While the robot plays, a mic frame whose reference is not written yet waits this long for it, milliseconds
(the speaker's callback thread can stall behind the GIL: measured in the real-time room under load)."""
GIVE_UP_LATE_MS = 500
"""A reference late for this long in a row (or this far behind at once) is broken: half duplex, milliseconds."""
REFERENCE_POLL_S = 0.005
RESIDUE_CUT_DB = 24.0
"""While the robot plays, a frame the canceller made this much quieter is its echo's residue, dB. (At 12 dB
the gate also zeroed the person's onset: WebRTC's suppressor ducks a new voice over the robot's by 13-45 dB
for its first 40-130 ms, until it sees double talk; measured with `botson eval duplex --ears-only`.)"""
RESIDUE_LEVEL_DB = -50.0
"""While the robot plays, a frame left quieter than this is residue too, dBFS."""
CONVERGE_MS = 3000
"""Robot speech the canceller needs to learn a room from cold; until then, frames while it plays are
silenced (half-duplex in effect): measured here, a cold WebRTC canceller leaked echo only 3-11 dB down
for the first 3 to 4 s of a reply (tests/ears/test_room.py self-interrupted without this)."""
ECHO_TAIL_MS = 400
"""The echo of a sample goes on this long (delay and reverberation): the residue test looks back so far."""
LINEAR_TRUSTED_CUT_DB = 20.0
"""The second canceller is used (for the words and the detector's double-talk test) only while it cuts the robot's
echo by this much in the median of its last LINEAR_WINDOW_FRAMES loud frames, dB: in the simulated room at the
ears level speex cuts 32-36 dB; through the turn loop (a 22.05 kHz speaker, the reference resampled at once) only
13 dB, and there its frames made the robot falter on its own echo (10 falters in 3 turns) and gave Whisper echo."""
LINEAR_WINDOW_FRAMES = 150
LINEAR_MIN_FRAMES = 50
RESIDUE_GAIN = 0.0
"""What a residue frame is scaled by: digital silence, which the voice detector never takes for speech."""


class EchoCanceller(Protocol):
    """Removes the far end (what the speaker played) from the near end (what the mic heard)."""

    name: str

    def process(self, mic: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """One 16 kHz int16 mic frame and what played over the same time: the mic without the echo."""
        ...


class WebrtcEchoCanceller:
    """WebRTC's AEC3 with noise suppression and a high-pass filter (livekit.rtc.AudioProcessingModule)."""

    name = "webrtc"

    def __init__(self) -> None:
        from livekit import rtc

        self._rtc = rtc
        self._apm = rtc.AudioProcessingModule(echo_cancellation=True, noise_suppression=True,
                                              high_pass_filter=True)

    def _frame(self, samples: np.ndarray) -> Any:
        """A 10 ms livekit AudioFrame holding the samples."""
        return self._rtc.AudioFrame(samples.astype("<i2").tobytes(), SPEECH_RATE_HZ, 1, len(samples))

    def process(self, mic: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Each 10 ms: the reference first (process_reverse_stream), then the mic it echoes into."""
        out = np.empty(len(mic), np.int16)
        for at in range(0, len(mic), APM_FRAME_SAMPLES):
            self._apm.process_reverse_stream(self._frame(reference[at : at + APM_FRAME_SAMPLES]))
            frame = self._frame(mic[at : at + APM_FRAME_SAMPLES])
            self._apm.process_stream(frame)
            out[at : at + APM_FRAME_SAMPLES] = np.frombuffer(frame.data, np.int16)
        return out


def echo_canceller(engine: str) -> tuple[EchoCanceller | None, str]:
    """The engine named by ears.echo_cancel, or None with the one-line reason Botson stays half-duplex."""
    if engine not in ECHO_ENGINES:
        raise ConfigError(f"ears.echo_cancel = {engine!r}: allowed values are {', '.join(ECHO_ENGINES)}")
    if engine == "none":
        return None, "ears.echo_cancel = 'none'"
    if engine == "speex":
        if not speex_available():
            return None, "ears.echo_cancel = 'speex' needs libspeexdsp (apt-get install libspeexdsp1)"
        return SpeexEchoCanceller(), ""
    if importlib.util.find_spec("livekit") is None:
        return None, f"ears.echo_cancel = {engine!r} needs the livekit package (pip install livekit)"
    return WebrtcEchoCanceller(), ""


def words_canceller(engine: str) -> tuple[EchoCanceller | None, str]:
    """The second canceller for the words with ears.echo_cancel = 'webrtc+speex' (else None), and the
    one-line note when libspeexdsp is missing (the words then come from WebRTC's output)."""
    if engine != "webrtc+speex":
        return None, ""
    if not speex_available():
        return None, "ears.echo_cancel = 'webrtc+speex': libspeexdsp is missing (apt-get install libspeexdsp1), " \
                     "the words come from WebRTC's output"
    return SpeexEchoCanceller(), ""


def half_duplex_notice(reason: str) -> str:
    """The one line Botson prints when it cannot cancel its echo."""
    return f"botson: {reason}: half-duplex, the mic is muted while Botson speaks"


def suppress_residue(mic: np.ndarray, cleaned: np.ndarray) -> np.ndarray:
    """While the robot plays: the cleaned frame, scaled down when it is only what the canceller left of the echo.

    While the reference plays, WebRTC leaves 30-50 dB of residue that webrtcvad (level-blind)
    can take for speech, most of all before it converges; the person talking over the robot
    keeps most of their level (see the README's double-talk numbers), so the test is the cut."""
    level = frame_level_db(cleaned)
    if level < RESIDUE_LEVEL_DB or level < frame_level_db(mic) - RESIDUE_CUT_DB:
        return (cleaned * RESIDUE_GAIN).astype(np.int16)
    return cleaned


class EchoCancelledSource:
    """An AudioSource whose frames have the robot's echo removed (wraps the mic).

    The mic's clock is its `frame_start_ms` (a live mic stamps each frame when captured),
    or its `position_ms` for files; the reference must be written on the same clock.
    While the robot speaks, a frame whose reference is not there yet waits for it (up to
    WAIT_FOR_REFERENCE_MS) and is silenced if it is still more than LATE_REFERENCE_MS late;
    `full_duplex` turns False (once, with `on_fallback(reason)`) when that lasts GIVE_UP_LATE_MS."""

    def __init__(self, source: AudioSource, canceller: EchoCanceller, reference: EchoReference,
                 on_fallback: Callable[[str], None] | None = None, words: EchoCanceller | None = None) -> None:
        self.inner = source
        self.canceller = canceller
        self.reference = reference
        self.name = f"{source.name}+aec:{canceller.name}" + (f"+{words.name}" if words else "")
        self.full_duplex = True
        self.on_fallback = on_fallback
        self.frame_start_ms = 0.0
        """Clock time of the first sample of the last frame yielded, milliseconds."""
        self.last_input: np.ndarray | None = None
        """The last frame as the mic heard it, before the canceller (the barge-in detector compares)."""
        self.reference_heard_ms = 0.0
        """Robot speech the canceller has processed so far, milliseconds (see CONVERGE_MS)."""
        self.last_cancelled: np.ndarray | None = None
        """The last frame as the canceller left it, before the residue gate (for measurements)."""
        self.words = words
        """A second canceller for what the recogniser hears while the robot's echo is about (None: the first)."""
        self.last_words: np.ndarray | None = None
        """The last frame for the words (the replay after a barge-in): the second canceller's output while
        the robot plays or its echo dies away, else the first's before the gate."""
        self.last_linear: np.ndarray | None = None
        """The second canceller's output of the last frame while the robot's echo is about and the stage has
        converged, else None: the person kept whole, for the barge-in detector's double-talk test."""
        self._late_run_ms = 0.0
        self._linear_cuts: deque[float] = deque(maxlen=LINEAR_WINDOW_FRAMES)

    @property
    def position_ms(self) -> float:
        """Audio yielded so far, milliseconds (the wrapped source's)."""
        return float(getattr(self.inner, "position_ms", 0.0))

    def _clock_ms(self) -> float:
        """Start of the frame just read from the inner source, on the reference's clock."""
        stamped = getattr(self.inner, "frame_start_ms", None)
        return float(stamped) if stamped is not None else self.position_ms - FRAME_MS

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The inner source's frames, each with the echo of what played meanwhile taken out."""
        async for frame in self.inner.frames():
            start_ms = self._clock_ms()
            self.frame_start_ms = start_ms
            if await self._late(start_ms + FRAME_MS):
                self.last_input = self.last_cancelled = self.last_words = frame
                self.last_linear = None
                yield np.zeros_like(frame)  # its echo cannot be taken out: never heard as the person
                continue
            self.last_input = frame
            reference = self.reference.read(start_ms, len(frame))
            playing = bool(self.reference.read(start_ms - ECHO_TAIL_MS, len(frame)).any() or reference.any())
            cleaned = self.canceller.process(frame, reference)
            self.last_cancelled = cleaned
            words = self._words(frame, reference, playing, cleaned) if self.words is not None else cleaned
            trusted = playing and self.linear_trusted
            self.last_words = words if trusted else cleaned
            self.reference_heard_ms += FRAME_MS if playing else 0.0
            self.last_linear = words if trusted and self.converged else None
            if not playing:
                yield cleaned
            elif not self.converged:
                yield np.zeros_like(cleaned)
            else:
                yield suppress_residue(frame, cleaned)

    def _words(self, frame: np.ndarray, reference: np.ndarray, playing: bool, cleaned: np.ndarray) -> np.ndarray:
        """The second canceller's output; while the robot plays, how much it cut a loud frame of echo alone is kept.

        Echo alone: WebRTC left only residue of it (suppress_residue). A person talking over the robot is kept
        whole by speex, and counting those frames read as a poor cut: after each barge-in speex's median fell to
        0.2-5 dB and it was distrusted for the next 3 s (turn loop, `botson eval duplex`)."""
        assert self.words is not None
        words = self.words.process(frame, reference)
        level = frame_level_db(frame)
        echo_alone = not suppress_residue(frame, cleaned).any()
        if playing and level > RESIDUE_LEVEL_DB and echo_alone:
            self._linear_cuts.append(level - frame_level_db(words))
        return words

    @property
    def linear_cut_db(self) -> float | None:
        """The second canceller's cut of the robot's echo, median of its last loud frames (None: too few), dB."""
        return float(np.median(self._linear_cuts)) if len(self._linear_cuts) >= LINEAR_MIN_FRAMES else None

    @property
    def linear_trusted(self) -> bool:
        """True while the second canceller removes the echo well enough to be listened to (LINEAR_TRUSTED_CUT_DB)."""
        cut_db = self.linear_cut_db
        return cut_db is not None and cut_db >= LINEAR_TRUSTED_CUT_DB

    @property
    def echo_free(self) -> bool:
        """What the turn-taking asks of a mic before it keeps it open while the robot speaks."""
        return self.full_duplex

    @property
    def converged(self) -> bool:
        """True once the canceller has heard CONVERGE_MS of the robot: its output is trusted while it plays."""
        return self.reference_heard_ms >= CONVERGE_MS

    async def _late(self, frame_end_ms: float) -> bool:
        """True if the speaker's reference, waited for up to WAIT_FOR_REFERENCE_MS, still lags the frame by more
        than LATE_REFERENCE_MS; late for GIVE_UP_LATE_MS in a row (or that far behind): half duplex, said once."""
        late_ms = self.reference.late_by_ms(frame_end_ms)
        waited_ms = 0.0
        while 0 < late_ms < GIVE_UP_LATE_MS and waited_ms < WAIT_FOR_REFERENCE_MS:
            await asyncio.sleep(REFERENCE_POLL_S)
            waited_ms += 1000 * REFERENCE_POLL_S
            late_ms = self.reference.late_by_ms(frame_end_ms)
        self._late_run_ms = self._late_run_ms + FRAME_MS if late_ms > LATE_REFERENCE_MS else 0.0
        if self.full_duplex and (late_ms >= GIVE_UP_LATE_MS or self._late_run_ms >= GIVE_UP_LATE_MS):
            self.full_duplex = False
            if self.on_fallback:
                self.on_fallback(f"the echo reference is {late_ms:.0f} ms late")
        return late_ms > LATE_REFERENCE_MS

    def mute(self, muted: bool) -> None:
        """Mute the wrapped source."""
        self.inner.mute(muted)

    def close(self) -> None:
        """Close the wrapped source."""
        self.inner.close()
