"""Voice activity detectors: is this 20 ms frame speech? (webrtcvad, or a simple energy gate)."""

from __future__ import annotations

from collections import deque
from typing import Protocol

import numpy as np

from botson.audio import SPEECH_RATE_HZ
from botson.config import EarsConfig
from botson.errors import ConfigError

VADS = ("webrtc", "energy")


class VoiceDetector(Protocol):
    """Decides per frame whether it holds speech; the endpointer owns everything else."""

    name: str

    def is_speech(self, frame: np.ndarray) -> bool:
        """True if this 16 kHz int16 frame (10, 20 or 30 ms) is voiced."""
        ...


class WebrtcVad:
    """Google's WebRTC VAD (webrtcvad-wheels): fast, robust enough for a quiet room."""

    name = "webrtc"

    def __init__(self, aggressiveness: int = 2) -> None:
        import webrtcvad

        if aggressiveness not in (0, 1, 2, 3):
            raise ConfigError(f"ears.vad_aggressiveness = {aggressiveness}: allowed values are 0, 1, 2, 3")
        self._vad = webrtcvad.Vad(aggressiveness)

    def is_speech(self, frame: np.ndarray) -> bool:
        """WebRTC's verdict on one frame."""
        return bool(self._vad.is_speech(frame.astype("<i2").tobytes(), SPEECH_RATE_HZ))


def frame_level_db(frame: np.ndarray) -> float:
    """RMS level of a frame in dB relative to full scale (-120 for digital silence)."""
    rms = float(np.sqrt(np.mean(frame.astype(np.float64) ** 2))) if len(frame) else 0.0
    return 20.0 * np.log10(max(rms, 1e-6) / 32768.0)


class EnergyVad:
    """Speech when the frame is well above a slowly tracked noise floor and above an absolute gate."""

    name = "energy"

    def __init__(self, threshold_db: float = -45.0, margin_db: float = 9.0) -> None:
        self.threshold_db = threshold_db
        self.margin_db = margin_db
        self.noise_floor_db = -70.0

    def is_speech(self, frame: np.ndarray) -> bool:
        """Level test against the gate; the floor follows quiet frames fast and loud ones slowly."""
        level = frame_level_db(frame)
        rate = 0.2 if level < self.noise_floor_db else 0.005
        self.noise_floor_db += rate * (level - self.noise_floor_db)
        return level > max(self.threshold_db, self.noise_floor_db + self.margin_db)


class NoiseFloor:
    """Tracks the room's noise level: a low percentile of the last few seconds of frame levels."""

    QUIETER_DB = 10.0
    """A frame this far under the floor: the room got quieter (a blast ended), so the louder past is dropped."""

    def __init__(self, window_frames: int = 150, percentile: float = 10.0, min_frames: int = 10) -> None:
        self._levels: deque[float] = deque(maxlen=window_frames)
        self.percentile = percentile
        self.min_frames = min_frames
        self._floor_db: float | None = None

    def forget_oldest(self) -> None:
        """Drop the oldest level (time passed without a level worth keeping)."""
        if self._levels:
            self._levels.popleft()

    def update(self, level_db: float) -> float | None:
        """Add a frame level; the current floor in dBFS, or None until enough frames were seen."""
        if self._floor_db is not None and level_db < self._floor_db - self.QUIETER_DB:
            self._levels.clear()
        self._levels.append(level_db)
        if len(self._levels) < self.min_frames:
            self._floor_db = None
            return None
        self._floor_db = float(np.percentile(np.fromiter(self._levels, float), self.percentile))
        return self._floor_db


QUIET_GATE_DB = 8.0
"""The gate in a long pause after speech (is_speech_after_quiet), dB over the floor. At the 6 dB gate a frame of
pink noise that webrtc calls speech started a pause's silence again and was judged as a new pause, on its own
pitch and words: on the turn set (`botson eval ears --turns`) 8 dB takes the splits from 33 to 24 of 204 and the
cut finished turns from 4 to 2, with the same waits; 10 dB did as well on splits but cost 1.6 points of word
error at 10 dB SNR (8 dB: none; docs/latency.md, Session 10)."""


class NoiseGatedVad:
    """A VAD whose 'speech' must also stand margin_db above the noise floor (steady noise is not speech)."""

    def __init__(self, inner: VoiceDetector, margin_db: float = 6.0) -> None:
        self.inner = inner
        self.margin_db = margin_db
        self.name = f"{inner.name}+gate"
        self._floor = NoiseFloor()

    def is_speech(self, frame: np.ndarray) -> bool:
        """The inner verdict, vetoed when the frame is within margin_db of the noise floor.

        Digital silence (a muted mic, while the robot speaks) is not the room: it is never speech and
        never counts towards the floor, or the room's noise would pass the gate after every reply; it
        only ages the floor's oldest frames out (a long one forgets the room, as before)."""
        return self._gated(frame, self.margin_db)

    def is_speech_after_quiet(self, frame: np.ndarray) -> bool:
        """As is_speech, behind the higher QUIET_GATE_DB: for the endpointer in a long pause after speech, where a
        noise frame would start the silence again (a voice going on stands higher over the room)."""
        return self._gated(frame, max(self.margin_db, QUIET_GATE_DB))

    def _gated(self, frame: np.ndarray, margin_db: float) -> bool:
        """The inner verdict unless the frame is digital silence or within margin_db of the floor."""
        if not frame.any():
            self._floor.forget_oldest()
            return False
        level = frame_level_db(frame)
        floor = self._floor.update(level)
        if floor is not None and level < floor + margin_db:
            return False
        return self.inner.is_speech(frame)


def make_vad(config: EarsConfig) -> VoiceDetector:
    """The VAD named by ears.vad, behind a noise gate unless ears.vad_noise_gate_db is 0."""
    inner: VoiceDetector
    if config.vad == "webrtc":
        inner = WebrtcVad(config.vad_aggressiveness)
    elif config.vad == "energy":
        inner = EnergyVad()
    else:
        raise ConfigError(f"ears.vad = {config.vad!r}: allowed values are {', '.join(VADS)}")
    return NoiseGatedVad(inner, config.vad_noise_gate_db) if config.vad_noise_gate_db > 0 else inner
