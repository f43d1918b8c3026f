"""Full-duplex turn-taking: the robot keeps listening while it speaks, and stops when the person talks.

Needs an echo-free mic (an echo canceller between the mic and the voice detector);
without one, the robot falls back to half duplex. The barge-in's audio, from just
before its onset, is replayed into the next listen, so the new utterance is heard
whole. What the history keeps of a cut reply is what the person heard of it; a
reply cut before its first word leaves the person's words to be answered with the
next utterance.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator
from typing import TYPE_CHECKING

import numpy as np

from botson.audio import Audio
from botson.conversation.reply import ReplyOutput
from botson.conversation.result import TurnResult
from botson.conversation.speculation import Speculator
from botson.conversation.turns.barge_in import BargeInWatch, Overlap
from botson.conversation.turns.half_duplex import HalfDuplex
from botson.ears.base import FRAME_MS, AudioSource, Utterance
from botson.events import ReplyInterrupted, TurnDone, VoicePaused, VoiceResumed, now_ms

if TYPE_CHECKING:
    from botson.conversation.robot import Robot


class FullDuplex(HalfDuplex):
    """Hear a whole turn, then speak while still listening: talking over the robot cuts its reply."""

    name = "full-duplex"
    mutes_mic = False

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.carried: list[np.ndarray] = []
        """Frames the barge-in watch heard that the next listen must hear first."""
        self.unanswered = ""
        """Words of a turn whose reply was cut before the person heard any of it."""
        self._paused: ReplyOutput | None = None
        self._last_text = ""

    def listening_source(self) -> AudioSource:
        """The mic, with what the barge-in watch already heard replayed first."""
        source = super().listening_source()
        carried, self.carried = self.carried, []
        return Replayed(source, carried) if carried else source

    async def answer(self, utterance: Utterance, turn: int, speculator: Speculator | None = None) -> TurnResult:
        """Reply while the watch listens; a confirmed barge-in cuts the reply."""
        ears = self.robot.ears
        assert ears is not None
        watch = BargeInWatch(ears.source, ears.endpointer.vad, getattr(ears.endpointer, "pre_roll_ms", 300))
        answering = asyncio.create_task(super().answer(utterance, turn, speculator))
        watching = asyncio.create_task(watch.watch(self._pause, self._resume))
        await asyncio.wait({answering, watching}, return_when=asyncio.FIRST_COMPLETED)
        if not watching.done() or watching.exception() is not None:
            watching.cancel()
            await asyncio.gather(watching, return_exceptions=True)
            self.carried = watch.heard()
            return await answering
        return await self._cut(answering, watching.result(), turn)

    async def _transcribe(self, audio: Audio, turn: int) -> str:
        """The transcript, after the words of a turn whose reply nobody heard."""
        text = await super()._transcribe(audio, turn)
        before, self.unanswered = self.unanswered, ""
        self._last_text = f"{before} {text}".strip() if before and text else text
        return self._last_text

    async def _cut(self, answering: asyncio.Task[TurnResult], overlap: Overlap, turn: int) -> TurnResult:
        """Stop the reply where the person heard it; keep the barge-in's audio for the next listen."""
        robot = self.robot
        out = robot.current_output if robot.current_output and robot.current_output.turn == turn else None
        answering.cancel()
        await asyncio.gather(answering, return_exceptions=True)
        self.carried, self._paused = overlap.frames, None
        paused_at_ms = overlap.paused_at_ms or now_ms()
        if out is None:
            return self._cut_before_reply(turn, overlap, paused_at_ms)
        result = await out.cut(overlap.onset_at_ms, paused_at_ms)
        if not result.reply:
            self.unanswered = result.transcript
        return result

    def _cut_before_reply(self, turn: int, overlap: Overlap, paused_at_ms: float) -> TurnResult:
        """The person went on before the reply had started: nothing was said, their words wait."""
        robot = self.robot
        transcript = self.unanswered = self._last_text
        robot.bus.emit(ReplyInterrupted(turn=turn, spoken="", reaction_ms=round(paused_at_ms - overlap.onset_at_ms, 1)))
        done_at = now_ms()
        timings = robot.clock.timings_ms(done_at) if robot.clock else {}
        robot.bus.emit(TurnDone(turn=turn, at_ms=done_at, timings_ms=timings))
        return TurnResult(turn=turn, transcript=transcript, interrupted=True, timings_ms=timings)

    def _pause(self) -> None:
        """Someone may be talking over the robot: fade its voice out."""
        out = self.robot.current_output
        if out is not None:
            self._paused = out
            out.voice.pause()
            self.robot.bus.emit(VoicePaused(turn=out.turn, onset_at_ms=now_ms()))

    def _resume(self) -> None:
        """It was a noise: the voice goes on where it stopped."""
        out, self._paused = self._paused, None
        if out is not None:
            out.voice.resume()
            self.robot.bus.emit(VoiceResumed(turn=out.turn))


class Replayed:
    """A source that yields some frames already heard, then the source's own."""

    def __init__(self, source: AudioSource, frames: list[np.ndarray]) -> None:
        self.source, self._frames = source, list(frames)
        self.name = source.name
        self._base_ms = float(getattr(source, "position_ms", 0.0)) - FRAME_MS * len(frames)
        self._replayed = 0

    @property
    def position_ms(self) -> float:
        """Audio yielded so far, in the source's time line."""
        if self._frames:
            return self._base_ms + FRAME_MS * self._replayed
        return float(getattr(self.source, "position_ms", 0.0))

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The replayed frames, then the source's."""
        while self._frames:
            self._replayed += 1
            yield self._frames.pop(0)
        async with contextlib.aclosing(self.source.frames()) as frames:  # type: ignore[type-var]
            async for frame in frames:
                yield frame

    def mute(self, muted: bool) -> None:
        """Mute the underlying source."""
        self.source.mute(muted)

    def close(self) -> None:
        """Close the underlying source."""
        self.source.close()
