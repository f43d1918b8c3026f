"""Speculative reply (ears.speculative_reply): answer the pause transcript during the end silence.

When the eager pause transcript is ready during the end silence, the brain starts
replying to it at once and the first sentences are synthesised, but nothing
reaches the bus, the body or the speaker. When the end of speech is confirmed on
the same audio (the snapshot, plus only silence when it was taken early) with the same text, what was held is released (gesture, then
voice) and the reply goes on live; if the person spoke again, it is dropped and
leaves the brain unchanged.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
from typing import TYPE_CHECKING

import numpy as np

from botson.audio import Audio
from botson.brain.brain import PendingReply
from botson.brain.repeats import sentence_key
from botson.conversation.reply import ReplyOutput
from botson.conversation.result import TurnResult
from botson.ears.eager import silent_tail_samples
from botson.events import StageError, now_ms

if TYPE_CHECKING:
    from botson.conversation.robot import Robot


class Speculation:
    """A reply started on a pause transcript during the end silence, held back until the end is confirmed."""

    def __init__(self, robot: Robot, audio: Audio, text: str, turn: int) -> None:
        self.audio, self.text = audio, text
        self.text_ready_at_ms = now_ms()
        """When the pause transcript this reply answers was ready (the turn's transcript time if used)."""
        self.failed = False
        """A backend failed before the end: the turn replies afresh rather than use this."""
        self.pending: PendingReply = robot.brain.speculate(text, turn)
        self.out = ReplyOutput(robot, turn, text, held=True)
        self._task = asyncio.create_task(self._run())

    async def _run(self) -> None:
        """Feed the brain's events to the held output (live once released); stop at a failure while held."""
        async for event in self.pending.events:
            if isinstance(event, StageError) and self.out.held:
                self.failed = True
                return
            self.out.take(event)

    def fits(self, audio: Audio, text: str) -> bool:
        """True when the utterance is this reply's audio (see continued_by), with the same transcript, and
        nothing failed."""
        return not self.failed and self.continued_by(audio, text)

    def continued_by(self, audio: Audio, text: str) -> bool:
        """True when the audio is the snapshot's plus at most the rest of the endpointer's silent tail (an
        early snapshot; after a quiet one, the VAD's hangover too), and its transcript is the one this
        reply answers: the same words (whisper's punctuation and case aside: the quiet snapshot's
        "...for happy" and the tail's "...for happy?" ask the same, and the reply restarted 260 ms late).

        Speech after the snapshot drops this speculation (Speculator.speech_resumed), so what may
        follow the snapshot here is silence, or the hangover's quiet frames, only."""
        mine, final = self.audio.samples, audio.samples
        extra = len(final) - len(mine)
        same_words = text == self.text or sentence_key(text) == sentence_key(self.text)
        return (bool(text) and same_words and 0 <= extra <= silent_tail_samples()
                and bool(np.array_equal(final[: len(mine)], mine)))

    async def use(self) -> TurnResult:
        """Release what was held, finish the reply live, commit it to the brain, end the turn."""
        self.out.release()
        try:
            await self._task
        except asyncio.CancelledError:  # cut by a barge-in: stop the backend too
            await self.pending.abort()
            raise
        self.pending.commit()
        self.out.result.speculation = "used"
        return await self.out.finish()

    async def drop(self) -> None:
        """Stop the reply (its stream closed, which stops the backend) and show nothing of it."""
        self._task.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await self._task
        await self.pending.abort()
        await self.out.cancel()


class Speculator:
    """Watches one turn's pause transcripts (an eager PauseWatcher) and keeps the speculation for the newest."""

    def __init__(self, robot: Robot, turn: int) -> None:
        self.robot, self.turn = robot, turn
        self.current: Speculation | None = None
        self._generation = 0
        """Bumped by every pause, resumption and the end: a transcript of an older one is stale."""
        self._listening = True
        self._in_pause = False
        """A snapshot of the current pause was taken (no speech since)."""
        self._waiters: set[asyncio.Task[None]] = set()
        """Tasks waiting for a pause transcript."""
        self._drops: set[asyncio.Task[None]] = set()
        """Speculations being stopped in the background."""
        self.dropped = 0
        """Speculations started this turn and thrown away."""

    def pause_transcribing(self, audio: Audio, text: concurrent.futures.Future[str]) -> None:
        """A pause snapshot is being transcribed: speculate on it when its text is ready, if still current.

        A pause's second snapshot (at the endpointer's tail, after an early one) is the same pause: the
        early one's transcript stays current."""
        if not self._in_pause:
            self._generation += 1
        self._in_pause = True
        keep(self._waiters, asyncio.create_task(self._when_ready(audio, text, self._generation)))

    def speech_resumed(self) -> None:
        """The person spoke again: the pending transcripts and the current speculation are stale."""
        self._in_pause = False
        self._generation += 1
        self._drop_current()

    def stop_listening(self) -> None:
        """The endpointer returned: no new speculation from here on."""
        self._listening = False
        self._generation += 1

    async def _when_ready(self, audio: Audio, future: concurrent.futures.Future[str], generation: int) -> None:
        """Wait for the pause transcript (in the loop); start the speculation if nothing happened since."""
        try:
            text = (await asyncio.shield(asyncio.wrap_future(future))).strip()
        except (Exception, asyncio.CancelledError):  # noqa: BLE001 - no speculation; the turn goes on as usual
            return
        if generation != self._generation or not self._listening or not text:
            return
        current = self.current
        if current is not None and len(audio.samples) <= len(current.audio.samples):
            return  # this pause's earlier snapshot, ready after the later one
        if current is not None and current.continued_by(audio, text):
            current.audio = audio  # the same words with the rest of the silent tail: keep the reply going
            return
        self._drop_current()
        self.current = Speculation(self.robot, audio, text, self.turn)

    def _drop_current(self) -> None:
        """Drop the current speculation in the background."""
        stale, self.current = self.current, None
        if stale is not None:
            self.dropped += 1
            keep(self._drops, asyncio.create_task(stale.drop()))

    async def take(self, audio: Audio, text: str) -> Speculation | None:
        """The speculation made for this utterance and transcript, or None (any other is dropped)."""
        speculation, self.current = self.current, None
        if speculation is not None and speculation.fits(audio, text):
            return speculation
        if speculation is not None:
            self.dropped += 1
            await speculation.drop()
        return None

    async def discard(self) -> None:
        """End of the turn: drop anything left and wait for the background work to stop."""
        self._listening = False
        self._drop_current()
        for waiter in self._waiters:
            waiter.cancel()  # shielded: the eager transcriber's own future is not cancelled
        tasks = [*self._waiters, *self._drops]
        if tasks:
            await asyncio.gather(*tasks, return_exceptions=True)


def keep(tasks: set[asyncio.Task[None]], task: asyncio.Task[None]) -> None:
    """Hold a reference to a background task until it is done (the loop keeps only weak ones)."""
    tasks.add(task)
    task.add_done_callback(tasks.discard)
