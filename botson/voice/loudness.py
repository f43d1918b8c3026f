"""How loud a sentence's audio is, frame by frame: what the face's mouth follows while the robot speaks."""

from __future__ import annotations

import numpy as np

from botson.audio import Audio

QUIET_DBFS = -50.0
"""At or below this level (RMS, dB full scale) the mouth is closed."""
LOUD_DBFS = -12.0
"""At or above this level the mouth is wide open."""


def loudness(audio: Audio, frame_ms: float) -> list[float]:
    """0..1 per frame_ms of audio: its RMS level between QUIET_DBFS and LOUD_DBFS (absolute, not per sentence)."""
    frame = max(int(audio.sample_rate_hz * frame_ms / 1000), 1)
    count = len(audio.samples) // frame
    if count == 0:
        return []
    floats = audio.samples[: count * frame].astype(np.float32).reshape(count, frame) / 32768.0
    rms = np.sqrt(np.mean(floats**2, axis=1))
    dbfs = 20 * np.log10(np.maximum(rms, 1e-9))
    levels = np.clip((dbfs - QUIET_DBFS) / (LOUD_DBFS - QUIET_DBFS), 0.0, 1.0)
    return [round(float(v), 2) for v in levels]
