"""How the words before a pause were said: the pitch contour and loudness of the last voiced part.

A finished statement ends with its pitch falling to the bottom of the speaker's
range (final lowering); a held phrase, where the person pauses to think, stays
level or rises a little towards what is still to come. This module measures
the contour on the last TAIL_WINDOW_MS of audio before the silence with a
plain normalised-autocorrelation pitch tracker (numpy only, about a millisecond
on a laptop core), so the end-of-turn decision can read it beside the words.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

INPUT_RATE_HZ = 16000
RATE_HZ = 8000
"""Pitch is tracked on the audio halved to 8 kHz (pitch and its first harmonics lie far below 4 kHz)."""
FRAME_SAMPLES = 320
"""40 ms analysis window: two periods of the lowest pitch tracked."""
HOP_SAMPLES = 160
"""20 ms between pitch estimates."""
HOP_MS = HOP_SAMPLES * 1000 // RATE_HZ
MIN_F0_HZ, MAX_F0_HZ = 70.0, 400.0
CLARITY = 0.45
"""Normalised autocorrelation peak above which a frame counts as pitched (voiced)."""
OCTAVE_PEAK = 0.85
"""A peak at a shorter lag this close to the highest one is the period (the highest may be two periods)."""
QUIET_BELOW_PEAK_DB = 35.0
"""Frames this far below the loudest one carry no usable pitch (breath, noise)."""
CONTEXT_MS = 2000
"""Audio before the pause read for the speaker's median pitch."""
TAIL_WINDOW_MS = 300
"""The last pitched stretch whose contour is measured."""
FINAL_MS = 100
"""The very end of the speech, whose pitch against the tail's lowest gives the final rise."""
OCTAVE_JUMP_ST = 7.0
"""A frame this far from the last few pitched ones is an octave error (moved by 12 st) or, if that does
not bring it within OCTAVE_NEAR_ST, dropped: the tracker takes half the period now and then."""
OCTAVE_NEAR_ST = 5.0


@dataclass(frozen=True)
class Contour:
    """The pitch at the end of the speech before a pause, against the speaker's own median."""

    end_st: float
    """Median pitch of the last TAIL_WINDOW_MS of pitched frames, in semitones from the utterance's median."""
    slope_st_per_s: float
    """Slope of the pitch over that stretch, semitones a second (negative: falling)."""
    pitched_ms: float
    """Pitched audio found in the context (little: the contour says nothing)."""
    snr_db: float = float("inf")
    """Speech level over the noise after it (low: the pitch track is unreliable); inf when not measured."""
    rise_st: float = 0.0
    """The last FINAL_MS against the lowest pitch of the tail, semitones: a yes/no question's final rise."""


_HALF_BAND = (np.sinc(np.arange(-15, 16) / 2) * np.hamming(31) / 2).astype(np.float32)
"""Low-pass at 4 kHz before dropping every other sample (31-tap windowed sinc)."""
_WINDOW = np.hanning(FRAME_SAMPLES).astype(np.float32)
_WINDOW_CORR = np.fft.irfft(np.abs(np.fft.rfft(_WINDOW, n=2 * FRAME_SAMPLES)) ** 2)[:FRAME_SAMPLES]
"""The window's own autocorrelation: dividing by it undoes the taper's fall with lag."""


def _frames(samples: np.ndarray) -> np.ndarray:
    """Overlapping analysis frames (one a row)."""
    count = 1 + (len(samples) - FRAME_SAMPLES) // HOP_SAMPLES
    if count <= 0:
        return np.zeros((0, FRAME_SAMPLES))
    index = np.arange(FRAME_SAMPLES)[None, :] + HOP_SAMPLES * np.arange(count)[:, None]
    return samples[index]


def pitch_hz(samples: np.ndarray) -> np.ndarray:
    """Pitch of each 20 ms hop in Hz (0 where unpitched) of 16 kHz float or int16 audio."""
    halved = np.convolve(np.asarray(samples, dtype=np.float32), _HALF_BAND, mode="same")[::2]
    frames = _frames(halved)
    if not len(frames):
        return np.zeros(0)
    frames = frames - frames.mean(axis=1, keepdims=True)
    energy = np.sum(frames**2, axis=1)
    spectrum = np.fft.rfft(frames * _WINDOW, n=2 * FRAME_SAMPLES, axis=1)
    autocorr = np.fft.irfft(spectrum.real**2 + spectrum.imag**2, axis=1)[:, :FRAME_SAMPLES]
    autocorr = autocorr / np.maximum(_WINDOW_CORR, 1e-9)
    autocorr = autocorr / np.maximum(autocorr[:, :1], 1e-12)
    lo, hi = int(RATE_HZ / MAX_F0_HZ), int(RATE_HZ / MIN_F0_HZ)
    lag = lo + _first_strong_peak(autocorr[:, lo - 1 : hi + 1])
    peak = autocorr[np.arange(len(lag)), lag]
    loud = 10 * np.log10(np.maximum(energy, 1e-12)) > 10 * np.log10(max(float(energy.max()), 1e-12)) - QUIET_BELOW_PEAK_DB
    return np.where((peak > CLARITY) & loud, RATE_HZ / _refined(autocorr, lag), 0.0)


def _first_strong_peak(band: np.ndarray) -> np.ndarray:
    """Per row, the shortest lag (index into band[1:-1]) at a local peak within OCTAVE_PEAK of the highest.

    A periodic signal correlates as well at two periods as at one: the highest peak alone picks an octave
    too low about as often as not."""
    inner = band[:, 1:-1]
    peaks = (inner > band[:, :-2]) & (inner >= band[:, 2:])
    strong = peaks & (inner >= OCTAVE_PEAK * np.max(np.where(peaks, inner, -np.inf), axis=1, keepdims=True))
    return np.where(strong.any(axis=1), np.argmax(strong, axis=1), np.argmax(inner, axis=1))


def _refined(autocorr: np.ndarray, lag: np.ndarray) -> np.ndarray:
    """Each peak's lag refined by a parabola through it and its neighbours (sub-sample pitch)."""
    rows = np.arange(len(lag))
    left, mid, right = autocorr[rows, lag - 1], autocorr[rows, lag], autocorr[rows, np.minimum(lag + 1, FRAME_SAMPLES - 1)]
    bend = left - 2 * mid + right
    shift = np.where(np.abs(bend) > 1e-9, 0.5 * (left - right) / np.where(np.abs(bend) > 1e-9, bend, 1.0), 0.0)
    return lag + np.clip(shift, -0.5, 0.5)


def snr_db(speech: np.ndarray, quiet: np.ndarray) -> float:
    """The loud part of the speech (90th percentile of 20 ms levels) over the mean level of the quiet after it."""
    frames = speech[-CONTEXT_MS * INPUT_RATE_HZ // 1000:]
    frames = frames[: len(frames) // 320 * 320].astype(np.float64).reshape(-1, 320)
    if not len(frames) or not len(quiet):
        return float("inf")
    loud = float(np.percentile(np.mean(frames**2, axis=1), 90))
    return 10 * float(np.log10(max(loud, 1e-12) / max(float(np.mean(quiet.astype(np.float64) ** 2)), 1e-12)))


def octave_fixed(semitones: np.ndarray) -> np.ndarray:
    """The track with octave errors moved back by 12 st and unfixable jumps set to NaN (frame by frame
    against the median of the last five kept frames: a glide passes, a sudden doubling does not)."""
    out = np.array(semitones, dtype=np.float64)
    kept = [float(out[0])] if len(out) else []
    for i in range(1, len(out)):
        jump = out[i] - float(np.median(kept[-5:]))
        if abs(jump) > OCTAVE_JUMP_ST:
            moved = out[i] - 12.0 * np.sign(jump)
            if abs(jump - 12.0 * np.sign(jump)) > OCTAVE_NEAR_ST:
                out[i] = np.nan
                continue
            out[i] = moved
        kept.append(float(out[i]))
    return out


def contour(samples: np.ndarray) -> Contour:
    """The contour at the end of the speech in samples (16 kHz; the trailing silence is ignored)."""
    context = np.asarray(samples[-CONTEXT_MS * INPUT_RATE_HZ // 1000:], dtype=np.float32)
    f0 = pitch_hz(context)
    pitched = np.flatnonzero(f0 > 0)
    if len(pitched) < 5:
        return Contour(0.0, 0.0, len(pitched) * float(HOP_MS))
    semitones = 12 * np.log2(f0[pitched] / np.median(f0[pitched]))
    last = pitched[-1]
    tail = pitched >= last - TAIL_WINDOW_MS // HOP_MS
    seconds = pitched[tail] * HOP_MS / 1000
    slope = float(np.polyfit(seconds, semitones[tail], 1)[0]) if tail.sum() >= 3 else 0.0
    return Contour(float(np.median(semitones[tail])), slope, len(pitched) * float(HOP_MS),
                   rise_st=final_rise_st(pitched, semitones))


def final_rise_st(frames: np.ndarray, semitones: np.ndarray) -> float:
    """The last FINAL_MS of pitched frames over the lowest pitch of the tail, on the octave-fixed track (a
    doubled frame at the very end would otherwise read as a rise)."""
    fixed = octave_fixed(semitones)
    frames, fixed = frames[~np.isnan(fixed)], fixed[~np.isnan(fixed)]
    tail = fixed[frames >= frames[-1] - TAIL_WINDOW_MS // HOP_MS]
    return float(np.median(fixed[frames >= frames[-1] - FINAL_MS // HOP_MS]) - np.min(tail))


class Tone(enum.Enum):
    """Where the pitch ended before a pause, against the speaker's median."""

    FALLEN = "fallen"
    """Below the median: the final lowering of a finished statement or wh-question."""
    LEVEL = "level"
    """At the median: a phrase held open (the person pauses to think)."""
    RISEN = "risen"
    """Well above it: a rising question."""


LEVEL_LOW_ST = -0.75
"""An end pitch above this many semitones from the median is not fallen (`botson eval ears --turns`)."""
RISEN_ST = 4.0
"""An end pitch this far above the median is a rise (a yes/no question), not a held level."""
FINAL_RISE_ST = float("inf")
"""A final rise this large (the last FINAL_MS over the tail's lowest) reads risen, whatever the tail's median:
a yes/no question dips, then rises ('Do you remember my name?' ends -0.75 st but rises 5 st). Off: at 4.5 st,
beside the question words, it saved 1 wait and cost 1 cut on the tuning part (docs/latency.md)."""
MIN_PITCHED_MS = 300
"""Less pitched audio than this before the pause (a one-word answer): the median is the tail itself."""
MIN_SNR_DB = float("-inf")
"""Below this speech-to-noise ratio the pitch is not read: off. At 15 dB (pink noise at 10 dB falls under it)
the delay at 10 dB drops back to 200 ms but the held-out splits there go from 3 to 8 of 24 (docs/latency.md)."""


def tone(found: Contour, level_low_st: float = LEVEL_LOW_ST, risen_st: float = RISEN_ST,
         min_pitched_ms: float = MIN_PITCHED_MS, min_snr_db: float = MIN_SNR_DB,
         final_rise_st: float = FINAL_RISE_ST) -> Tone | None:
    """The contour read as fallen, level or risen; None when too little was pitched, or too noisy, to say."""
    if found.pitched_ms < min_pitched_ms or found.snr_db < min_snr_db:
        return None
    if found.end_st >= risen_st or found.rise_st >= final_rise_st:
        return Tone.RISEN
    return Tone.FALLEN if found.end_st <= level_low_st else Tone.LEVEL
