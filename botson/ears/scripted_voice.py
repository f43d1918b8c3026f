"""The robot's reply as the speaker plays it, frame by frame, for the ears-level duplex evaluation.

It does to the reply what the turn loop does to the voice: pause() fades it out over
FADE_MS and holds its place (PAUSE: pitched speech may be starting), resume() goes on
from there (RESUME: it was a noise), stop() fades it out for good (BARGE_IN). Like the
real speaker (voice/speakers.py) a fade starts at the next block and a resumed reply
starts again where the fade began. `silent_at_ms` is when the last fade ended: the
moment the robot's audio stopped at the speaker.
"""

from __future__ import annotations

import numpy as np

from botson.voice.speakers import FADE_MS

PLAYING, FADING, SILENT = "playing", "fading", "silent"


class ScriptedVoice:
    """One reply at 16 kHz starting at start_ms on the turn's clock; blocks of it on request."""

    def __init__(self, samples: np.ndarray, start_ms: float, samples_per_ms: int = 16) -> None:
        self.samples = samples.astype(np.float64)
        self.start_ms = start_ms
        self.per_ms = samples_per_ms
        self.cursor = 0
        """Samples of the reply played (a fade does not advance it: a resumed reply repeats the faded part)."""
        self.state = PLAYING
        self.stopped = False
        self._faded = 0
        self.silent_at_ms: float | None = None
        """Turn time at which the last fade out ended, milliseconds (None: never faded)."""
        self.pauses = 0

    @property
    def fade_samples(self) -> int:
        """Length of a fade out, samples."""
        return FADE_MS * self.per_ms

    def pause(self) -> None:
        """Fade out from the next block and hold the place."""
        if self.state == PLAYING and not self.stopped:
            self.state, self._faded = FADING, 0
            self.pauses += 1

    def resume(self) -> None:
        """Go on from where the fade began (a paused, not stopped, reply)."""
        if not self.stopped and self.state != PLAYING:
            self.state = PLAYING

    def stop(self) -> None:
        """Fade out from the next block, for good."""
        self.stopped = True
        if self.state == PLAYING:
            self.state, self._faded = FADING, 0

    def block(self, at_ms: float, count: int) -> np.ndarray:
        """The count samples that go to the speaker from turn time at_ms on (zeros: nothing plays)."""
        out = np.zeros(count)
        offset = int(round((at_ms - self.start_ms) * self.per_ms))
        if offset < 0 or self.state == SILENT or self.cursor >= len(self.samples):
            return out
        if self.state == PLAYING:
            piece = self.samples[self.cursor : self.cursor + count]
            self.cursor += len(piece)
            out[: len(piece)] = piece
            return out
        start = self.cursor + self._faded
        piece = self.samples[start : start + min(count, self.fade_samples - self._faded)]
        ramp = 1.0 - (self._faded + np.arange(len(piece))) / self.fade_samples
        out[: len(piece)] = piece * ramp
        self._faded += len(piece)
        if self._faded >= self.fade_samples or start + len(piece) >= len(self.samples):
            self.state = SILENT
            self.silent_at_ms = at_ms + len(piece) / self.per_ms
        return out

    @property
    def over(self) -> bool:
        """True once the whole reply was played (or it was stopped and has faded out)."""
        return self.cursor >= len(self.samples) or (self.stopped and self.state == SILENT)
