"""A simulated room: what the robot's speaker plays reaches its microphone, with the person's voice.

The echo is the speaker's output convolved with a decaying impulse response (a direct
path after delay_ms, then a reverberant tail of rt60_ms), scaled by gain; the mic also
hears the scripted person and the room's noise. The room has its own clock in samples
at 16 kHz. Verbs: play() (the speaker side), say() (the person), hear() (the mic side);
FakeSoundDevice.place_in_room() puts its fake devices in one, and the duplex evaluation
renders scripted turns through one faster than real time.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, float_to_int16

SAMPLES_PER_MS = SPEECH_RATE_HZ // 1000


@dataclass(frozen=True)
class RoomAcoustics:
    """How the room carries the robot's voice back to its mic."""

    delay_ms: float = 20.0
    """Speaker to mic: the direct path plus the devices' buffering, milliseconds."""
    gain: float = 0.5
    """Echo level against what the speaker played (1.0: the echo is as loud as the output)."""
    rt60_ms: float = 300.0
    """Reverberation time: the tail decays by 60 dB over this, milliseconds."""
    tail_ms: float = 250.0
    """Length of the impulse response after the direct path, milliseconds."""
    noise_db: float = -70.0
    """The room's steady noise at the mic, RMS dBFS."""
    seed: int = 0
    """Seed of the reverberant tail and of the noise."""

    def impulse_response(self) -> np.ndarray:
        """The room's impulse response at 16 kHz, unit energy times gain (delay as leading zeros)."""
        rng = np.random.default_rng(self.seed)
        count = int(self.tail_ms * SAMPLES_PER_MS)
        t_s = np.arange(count) / SPEECH_RATE_HZ
        tail = rng.normal(0.0, 1.0, count) * np.exp(-6.91 * t_s / (self.rt60_ms / 1000.0))
        tail[0] = 3.0  # the direct path stands above the reflections
        tail *= self.gain / np.sqrt(np.sum(tail**2))
        return np.concatenate([np.zeros(int(self.delay_ms * SAMPLES_PER_MS)), tail])


class Room:
    """A timeline of sound at the mic: echoes of what played, the person's speech; noise on hearing."""

    def __init__(self, acoustics: RoomAcoustics | None = None) -> None:
        self.acoustics = acoustics or RoomAcoustics()
        self._ir = self.acoustics.impulse_response()
        self._sound = np.zeros(0, np.float64)
        self._base = 0
        self._heard_until = 0
        self._rng = np.random.default_rng(self.acoustics.seed + 1)
        self._lock = threading.Lock()
        self.echo_energy = 0.0
        """Sum of squared echo samples mixed in so far (for echo-removed measurements)."""
        self.sounding_until = 0
        """Sample index just after the last non-silent sample the speaker played (when its voice stopped)."""

    @property
    def heard_until(self) -> int:
        """Sample index up to which the mic has heard, on the room's clock."""
        return self._heard_until

    def play(self, samples: np.ndarray, at: int) -> None:
        """The speaker plays 16 kHz int16 samples from sample index at: their echo reaches the mic."""
        if not len(samples):
            return
        echo = np.convolve(samples.astype(np.float64), self._ir)
        loud = np.flatnonzero(np.abs(samples) > 1)
        with self._lock:
            if len(loud):
                self.sounding_until = max(self.sounding_until, at + int(loud[-1]) + 1)
            self.echo_energy += float(np.sum(echo**2))
            self._mix(echo, at)

    def say(self, audio: Audio, at_ms: float | None = None) -> float:
        """The person speaks at at_ms on the room's clock (default: where the mic is now); returns at_ms."""
        at = self._heard_until if at_ms is None else int(at_ms * SAMPLES_PER_MS)
        with self._lock:
            self._mix(audio.resampled(SPEECH_RATE_HZ).samples.astype(np.float64), at)
        return at / SAMPLES_PER_MS

    def hear(self, at: int, count: int) -> np.ndarray:
        """What the mic picks up over count samples from index at: sound plus noise, int16."""
        with self._lock:
            self._grow(at + count)
            block = np.zeros(count)
            lo = max(at, self._base)
            if lo < at + count:
                block[lo - at :] = self._sound[lo - self._base : at + count - self._base]
            self._heard_until = max(self._heard_until, at + count)
            self._forget_before(self._heard_until - SPEECH_RATE_HZ)
        noise_rms = 32768.0 * 10 ** (self.acoustics.noise_db / 20)
        return float_to_int16((block + self._rng.normal(0.0, noise_rms, count)) / 32768.0)

    def _mix(self, sound: np.ndarray, at: int) -> None:
        """Add sound to the timeline from index at (caller holds the lock)."""
        self._grow(at + len(sound))
        lo = at - self._base
        if lo < 0:
            sound, lo = sound[-lo:], 0
        self._sound[lo : lo + len(sound)] += sound

    def _grow(self, end: int) -> None:
        """Make the timeline reach sample index end."""
        missing = end - self._base - len(self._sound)
        if missing > 0:
            self._sound = np.concatenate([self._sound, np.zeros(missing)])

    def _forget_before(self, index: int) -> None:
        """Drop the timeline before index (already heard)."""
        drop = min(len(self._sound), index - self._base)
        if drop > 0:
            self._sound = self._sound[drop:]
            self._base += drop
