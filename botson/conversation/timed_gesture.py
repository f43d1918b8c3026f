"""A gesture timed to the reply's speech: started with each sentence's words, fitted to its audio, cut at the end.

With `body.timed_to_speech`, the gesture waits for the voice: when a
sentence's first sample goes out (AudioStarted, which carries the sentence's
audio length from the voice engine) the gesture starts, retimed to last as
long as that sentence (stretched, looped or cut: botson/body/fit.py), so its
accent lands on the sentence's start and it ends with its words. The next
sentence starts it again. A sentence that begins while the body is still
moving gets what is left of it, if enough is left to play. When the last
sentence has been spoken (or a barge-in cut the voice), a gesture still
playing goes back to rest at once, at the speed limit, so the robot neither
freezes in the middle of a long answer nor keeps dancing after a short one.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable, Coroutine
from typing import Any

from botson.body.base import Body

MIN_PLAY_MS = 800.0
"""Shortest a fitted play lasts, ms: a one-word reply still gets a gesture (cut back to rest when it ends)."""
MIN_LEFT_MS = 500.0
"""A later sentence whose audio has less than this left once the body is free gets no play of its own, ms."""


class SpeechTimedGesture:
    """Plays a gesture with each sentence, fitted to its audio; rests the body when the voice ends."""

    def __init__(self, body: Body, play_fitted: Callable[[float], Coroutine[Any, Any, bool]]) -> None:
        self.body = body
        self.play_fitted = play_fitted
        """Starts the gesture retimed to last the given ms (0: as it is); returns whether the body took it."""
        self.plays = 0
        """How many times the gesture was started."""
        self.targets_ms: list[float] = []
        """The length each play was fitted to, ms."""
        self._starts: asyncio.Queue[tuple[float, float]] = asyncio.Queue()
        self._task: asyncio.Task[None] | None = None

    def sentence_started(self, audio_ms: float) -> None:
        """The voice began a sentence lasting audio_ms (AudioStarted): play the gesture with it."""
        self._starts.put_nowait((time.monotonic(), audio_ms))
        if self._task is None:
            self._task = asyncio.create_task(self._loop())

    async def _loop(self) -> None:
        """For each sentence start, once the body is free: the gesture fitted to what is left of the sentence."""
        while True:
            started_s, audio_ms = await self._starts.get()
            if not await self.body.wait_idle(max(audio_ms, MIN_PLAY_MS) / 1000):
                continue
            left_ms = audio_ms - (time.monotonic() - started_s) * 1000
            if self.plays and left_ms < MIN_LEFT_MS:
                continue
            target_ms = max(left_ms, MIN_PLAY_MS) if audio_ms > 0 else 0.0  # unknown length: played whole
            if await self.play_fitted(target_ms):
                self.plays += 1
                self.targets_ms.append(round(target_ms))

    async def voice_ended(self) -> None:
        """The reply has been spoken (or cut): stop following it, and send a gesture still playing to rest."""
        if self._task:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        if getattr(self.body, "busy", False):
            await self.body.rest()
