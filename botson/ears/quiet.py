"""The speech going quiet: a frame far below the utterance's own level, even while the VAD still says voiced.

WebRTC's VAD keeps calling frames speech for 100 to 140 ms after a voice falls silent (its hangover),
unless the noise gate vetoes them (it does once it knows the room's floor; it does not while its
floor is being relearnt, as after every utterance that ends far below it, as in the bench). A frame
drop_db below the loud part of this utterance is the voice gone quiet: the endpointer starts the
speculative pause snapshot on a run of such frames, so the reply can start before the VAD lets go.
It is a cue for the speculation only: the end of the turn is still the VAD's silence and the
end-of-turn decision.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from botson.ears.vad import frame_level_db

LEVEL_FRAMES = 150
"""Loud frames (3 s) the utterance's level is read from."""
LEVEL_PERCENTILE = 90.0
"""The utterance's level: this percentile of its recent voiced frames (its loud part, not one click)."""
MIN_LEVEL_FRAMES = 10
"""Voiced frames needed before a level is trusted (200 ms of speech)."""


class QuietCue:
    """Per listen(): tracks the utterance's level and says whether a frame is quiet against it."""

    def __init__(self, drop_db: float) -> None:
        self.drop_db = drop_db
        self._levels: deque[float] = deque(maxlen=LEVEL_FRAMES)
        self._level_db: float | None = None

    def reset(self) -> None:
        """A new utterance: forget the last one's level."""
        self._levels.clear()
        self._level_db = None

    @property
    def level_db(self) -> float | None:
        """The utterance's loud level so far in dBFS (None before MIN_LEVEL_FRAMES voiced frames)."""
        return self._level_db

    def is_quiet(self, frame: np.ndarray, voiced: bool) -> bool:
        """True for an unvoiced frame, or a voiced one drop_db or more below the utterance's level.

        Voiced frames that are not quiet update the level (a quiet one never raises the bar)."""
        if not voiced:
            return True
        level = frame_level_db(frame)
        if self._level_db is not None and level <= self._level_db - self.drop_db:
            return True
        self._levels.append(level)
        if len(self._levels) >= MIN_LEVEL_FRAMES:
            self._level_db = float(np.percentile(np.fromiter(self._levels, float), LEVEL_PERCENTILE))
        return False
