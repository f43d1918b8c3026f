"""A gesture timed to the reply's speech: looped on sentence starts while the voice goes on, cut at its end.

With `body.timed_to_speech`, the gesture that starts with the sentiment is
played again from the next sentence's start each time it finishes while the
robot is still speaking (so the gesture's accent lands on a sentence start),
or after STILL_S if no sentence starts by then (so a long answer isn't a
frozen robot), and when the last sentence has
been spoken a gesture still playing goes back to rest at once, at the speed
limit (so the robot doesn't keep dancing after a short answer). A barge-in
that stops the voice stops the gesture the same way.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Coroutine
from typing import Any

from botson.body.base import Body

REPLAY_WAIT_S = 30.0
"""Longest wait for a gesture to finish before the loop gives up, seconds."""
STILL_S = 0.3
"""Longest the body stands still between plays waiting for a sentence start, seconds: after it, the gesture
plays again anyway, so the end of a long sentence is not a frozen robot (and the cut at the voice's end
keeps the gesture's end within this of the audio's)."""


class SpeechTimedGesture:
    """Replays a gesture on sentence starts while the voice speaks; rests the body when the voice ends."""

    def __init__(self, body: Body, replay: Callable[[], Coroutine[Any, Any, bool]], still_s: float = STILL_S) -> None:
        self.body = body
        self.still_s = still_s
        self.replay = replay
        """Starts the gesture again (a fresh seed), returns whether the body took it."""
        self.plays = 1
        """How many times the gesture was started (the first by the reply itself)."""
        self._sentence_started = asyncio.Event()
        self._task: asyncio.Task[None] | None = None

    def start(self, *_first_play: object) -> None:
        """Begin watching once the first play has started (a done-callback of its task)."""
        self._task = asyncio.create_task(self._loop())

    def sentence_started(self) -> None:
        """The voice began a sentence (AudioStarted)."""
        self._sentence_started.set()

    async def _loop(self) -> None:
        """After each play, wait for a sentence start, then play again."""
        while await self.body.wait_idle(REPLAY_WAIT_S):
            self._sentence_started.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._sentence_started.wait(), self.still_s)
            if not await self.replay():
                return
            self.plays += 1

    async def voice_ended(self) -> None:
        """The reply has been spoken: stop looping, and cut a gesture still playing back to rest."""
        if self._task:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
        if getattr(self.body, "busy", False):
            await self.body.rest()
