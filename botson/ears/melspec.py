"""Whisper-style log-mel features in numpy: what the Smart Turn model reads (80 mel bands x 800 frames = 8 s).

Whisper's recipe: the waveform normalised to zero mean and unit variance, a
400-sample periodic Hann window every 160 samples (10 ms) on the signal
reflect-padded by 200 at each end, the power spectrum projected onto 80
Slaney-normalised triangular mel bands from 0 to 8 kHz, log10 with a floor,
clamped to 8 (80 dB) below the loudest value, then (x + 4) / 4. The last
frame is dropped, so 128000 samples give exactly 800 frames.
"""

from __future__ import annotations

import numpy as np

SAMPLE_RATE_HZ = 16000
WINDOW_SAMPLES = 400
HOP_SAMPLES = 160
MEL_BANDS = 80
WINDOW_S = 8
"""Seconds of audio the turn model sees (the newest ones)."""
WINDOW_FRAMES = WINDOW_S * SAMPLE_RATE_HZ // HOP_SAMPLES


def _slaney_mel(hz: np.ndarray) -> np.ndarray:
    """Hertz to Slaney mels: linear (3 per 200 Hz) below 1 kHz, logarithmic above."""
    hz = np.asarray(hz, dtype=np.float64)
    linear = hz * 3.0 / 200.0
    logarithmic = 15.0 + np.log(np.maximum(hz, 1e-9) / 1000.0) * (27.0 / np.log(6.4))
    return np.where(hz >= 1000.0, logarithmic, linear)


def _slaney_hz(mel: np.ndarray) -> np.ndarray:
    """Slaney mels back to hertz (the inverse of _slaney_mel)."""
    mel = np.asarray(mel, dtype=np.float64)
    linear = mel * 200.0 / 3.0
    logarithmic = 1000.0 * np.exp((mel - 15.0) * (np.log(6.4) / 27.0))
    return np.where(mel >= 15.0, logarithmic, linear)


def mel_filters(bands: int = MEL_BANDS, fft_size: int = WINDOW_SAMPLES, rate_hz: int = SAMPLE_RATE_HZ) -> np.ndarray:
    """Triangular filters (bands x fft_size // 2 + 1), each scaled to unit area (Slaney norm)."""
    edges_hz = _slaney_hz(np.linspace(_slaney_mel(np.array(0.0)), _slaney_mel(np.array(rate_hz / 2)), bands + 2))
    bins_hz = np.linspace(0.0, rate_hz / 2, fft_size // 2 + 1)
    lower, centre, upper = edges_hz[:-2, None], edges_hz[1:-1, None], edges_hz[2:, None]
    rising = (bins_hz[None, :] - lower) / (centre - lower)
    falling = (upper - bins_hz[None, :]) / (upper - centre)
    triangles = np.clip(np.minimum(rising, falling), 0.0, None)
    return triangles * (2.0 / (upper - lower))


_FILTERS = mel_filters()
_WINDOW = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(WINDOW_SAMPLES) / WINDOW_SAMPLES)


def last_window(samples: np.ndarray, seconds: int = WINDOW_S) -> np.ndarray:
    """The newest `seconds` of float audio, zero-padded at the front when shorter."""
    wanted = seconds * SAMPLE_RATE_HZ
    samples = np.asarray(samples, dtype=np.float32)[-wanted:]
    return np.concatenate([np.zeros(wanted - len(samples), np.float32), samples])


def log_mel(samples: np.ndarray) -> np.ndarray:
    """Whisper log-mel features (MEL_BANDS x len // HOP_SAMPLES) of 16 kHz float audio, float32."""
    x = np.asarray(samples, dtype=np.float32)
    x = (x - x.mean()) / np.sqrt(x.var() + 1e-7)
    half = WINDOW_SAMPLES // 2
    padded = np.pad(x.astype(np.float64), half, mode="reflect")
    count = 1 + (len(padded) - WINDOW_SAMPLES) // HOP_SAMPLES
    starts = np.arange(count)[:, None] * HOP_SAMPLES + np.arange(WINDOW_SAMPLES)[None, :]
    power = np.abs(np.fft.rfft(padded[starts] * _WINDOW, axis=1)) ** 2
    mel = np.log10(np.maximum(power @ _FILTERS.T, 1e-10)).T[:, :-1]
    mel = np.maximum(mel, mel.max() - 8.0)
    return ((mel + 4.0) / 4.0).astype(np.float32)


def turn_features(samples: np.ndarray) -> np.ndarray:
    """The turn model's input (1 x 80 x 800): features of the last 8 s, zero-padded at the front."""
    return log_mel(last_window(samples))[None, :, :WINDOW_FRAMES]
