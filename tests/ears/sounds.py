"""Test sounds made on the spot: noise and clicks."""

from __future__ import annotations

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio


def noise(duration_ms: float, level_db: float, seed: int = 0) -> Audio:
    """White noise at an RMS level in dBFS."""
    rng = np.random.default_rng(seed)
    count = int(SPEECH_RATE_HZ * duration_ms / 1000)
    rms = 32768.0 * 10 ** (level_db / 20)
    samples = np.clip(rng.normal(0, rms, count), -32768, 32767).astype(np.int16)
    return Audio(samples, SPEECH_RATE_HZ)


def click(duration_ms: float = 40) -> Audio:
    """A short loud burst, like a tap on the mic or a cough."""
    return noise(duration_ms, -10, seed=7)
