"""How loud a sentence's audio is, frame by frame: what the face's mouth follows while the robot speaks."""

from __future__ import annotations

import numpy as np

from botson.audio import Audio

QUIET_DBFS = -50.0
"""At or below this level (RMS, dB full scale) the mouth is closed."""
LOUD_DBFS = -12.0
"""At or above this level the mouth is wide open."""
LEAD_KEEP_MS = 10.0
"""Silence kept before the first sound when a reply's lead silence is cut, milliseconds."""
LEAD_WINDOW_MS = 5.0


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


def without_lead_silence(audio: Audio, keep_ms: float = LEAD_KEEP_MS, quiet_dbfs: float = QUIET_DBFS) -> Audio:
    """The audio from keep_ms before its first LEAD_WINDOW_MS window above quiet_dbfs (all of it if none is).

    piper starts every sentence with 30 to 60 ms of near-silence: at a reply's first sentence that is
    time the person waits after the speaker has started."""
    window = max(int(audio.sample_rate_hz * LEAD_WINDOW_MS / 1000), 1)
    count = len(audio.samples) // window
    if count == 0:
        return audio
    floats = audio.samples[: count * window].astype(np.float32).reshape(count, window) / 32768.0
    loud = np.flatnonzero(20 * np.log10(np.maximum(np.sqrt(np.mean(floats**2, axis=1)), 1e-9)) > quiet_dbfs)
    start = int(loud[0]) * window - int(audio.sample_rate_hz * keep_ms / 1000) if len(loud) else 0
    return Audio(audio.samples[start:], audio.sample_rate_hz) if start > 0 else audio
