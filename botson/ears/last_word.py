"""When the person's last word ended: the utterance's last frame well above its own noise floor.

webrtc's VAD keeps calling steady noise speech after the voice stops: over 20 dB of pink
noise its last voiced frame came up to 2.6 s after the last word of the turn set's
sentences (p95 1 s), and in full duplex 17 of 30 new sentences said 2.5 s after a finished
one were taken for its continuation (the rejoin window counts from the last word). So the
window reads the level: the last 20 ms frame LOUD_OVER_FLOOR_DB above the utterance's
quietest tenth, when that is at least MIN_LAG_MS before the VAD's end (a shorter lag is
the word's own fading end: clean, the VAD's end stands). On the turn set that frame ends at
most 10 ms after the last word at 20 dB, 0 ms at the p95 at 10 dB; through the full-duplex
loop at 20 dB the false rejoins went from 17 to 1 of 30 (docs/latency.md, Session 10).
"""

from __future__ import annotations

import numpy as np

from botson.audio import SPEECH_RATE_HZ
from botson.ears.base import FRAME_MS, Utterance
from botson.ears.endpoint import TAIL_MS

LOUD_OVER_FLOOR_DB = 10.0
"""A frame this far above the utterance's noise floor is still the voice, dB (6 dB let pink noise through)."""
FLOOR_PERCENTILE = 10
"""The noise floor: this percentile of the utterance's frame levels (its pre-roll, its tail and the gaps between
words are the room)."""
MIN_LAG_MS = 300.0
"""A shorter lag is the last word's own fading end (clean, the VAD's end is the word's): the VAD's end stands."""
DIGITAL_SILENCE_DB = -100.0
"""Frames at or below this are no room at all (a simulated mic's zeros): not counted in the floor, dBFS."""


def last_loud_end_ms(samples: np.ndarray) -> float | None:
    """Where the last frame LOUD_OVER_FLOOR_DB over the floor ends, ms from the start (None: no such frame)."""
    size = SPEECH_RATE_HZ * FRAME_MS // 1000
    count = len(samples) // size
    if count == 0:
        return None
    frames = samples[: count * size].astype(np.float64).reshape(count, size)
    rms = np.sqrt(np.mean(frames**2, axis=1))
    levels = 20.0 * np.log10(np.maximum(rms, 1e-6) / 32768.0)  # vad.frame_level_db, every frame at once
    heard = levels[levels > DIGITAL_SILENCE_DB]
    if len(heard) == 0:
        return None
    loud = np.nonzero(levels >= float(np.percentile(heard, FLOOR_PERCENTILE)) + LOUD_OVER_FLOOR_DB)[0]
    return float((loud[-1] + 1) * FRAME_MS) if len(loud) else None


def last_word_lag_ms(utterance: Utterance) -> float:
    """How long before the VAD's last voiced frame the last loud frame ended (0: the same, or not known)."""
    samples = utterance.audio.resampled(SPEECH_RATE_HZ).samples
    silence_ms = utterance.end_detected_audio_ms - utterance.end_audio_ms  # no end detected (0): a full tail
    tail_ms = float(TAIL_MS) if not utterance.end_detected_audio_ms else min(float(TAIL_MS), max(0.0, silence_ms))
    vad_end_ms = len(samples) * 1000 / SPEECH_RATE_HZ - tail_ms
    loud_end_ms = last_loud_end_ms(samples)
    lag_ms = vad_end_ms - loud_end_ms if loud_end_ms is not None else 0.0
    return lag_ms if lag_ms >= MIN_LAG_MS else 0.0


def last_word_at_ms(utterance: Utterance) -> float:
    """Monotonic time (events.now_ms) at which the person's last word ended: the VAD's last voiced frame, less
    the noise it called speech after the voice."""
    return utterance.speech_end_at_ms - last_word_lag_ms(utterance)
