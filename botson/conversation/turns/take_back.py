"""Taking back an end of turn: the person went on before the robot's voice started.

The ears decide a turn is over; the reply reaches the speaker some 450-500 ms later.
When the person speaks again in that time (they had only paused to think), a good
listener does not answer the first half. Here the robot drops the reply in flight
(the model's request, the audio synthesised and not played, a gesture it started,
which eases back to rest), looks back at the person (EndTakenBack: the thinking
glance turns back, as when they go on through a held pause), and hears on: the
endpointer continues the same utterance, so its whole audio is transcribed at the
next end and the model gets one sentence. Then the end is decided again.

Words, not noises: the barge-in detector's test (ears/bargein.py) reads the mic
after the end: a burst takes the end back once it holds take_back_min_speech_ms of
voiced, pitched audio; a cough, a click or a breath (unpitched, or too short) does
not. While a pitched burst is still undecided the first word waits for it
(voice_may_start), so a continuation that starts just before the voice is still
caught. Once the voice has started, half duplex goes on as before: the mic is
muted while the robot speaks.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Coroutine
from typing import TYPE_CHECKING, Any

import numpy as np

from botson.conversation.result import TurnClock, TurnResult
from botson.ears.bargein import BARGE_IN, PAUSE, PAUSE_AFTER_MS, RESUME, BargeInDetector
from botson.ears.base import AudioSource
from botson.ears.vad import make_vad
from botson.events import BargeIn, EndTakenBack, now_ms

HELD_PAUSE_MS = 1000 + 2 * PAUSE_AFTER_MS
"""The longest silence the first-word floor holds the voice for: issue 12's mid-sentence pauses of up to 1 s, and
the voiced frames (bargein.PAUSE_AFTER_MS) that then hold the voice, twice. An end decided after a longer silence
(the unsure 1.2 s wait, a quarter of finished turns) starts the voice as soon as it is ready, rather than
first_word_after_end_ms later: nobody in the turn set pauses that long inside a sentence."""

if TYPE_CHECKING:
    from botson.conversation.robot import Robot


class EndWatch:
    """Reads the mic after the end of the turn until the voice starts: the person's words, or nothing."""

    def __init__(self, detector: BargeInDetector, earliest_voice_ms: float = 0.0) -> None:
        self.detector = detector
        self.earliest_voice_ms = earliest_voice_ms
        """now_ms before which the voice does not start."""
        self.frames: list[np.ndarray] = []
        """Every frame read since the end (the utterance goes on with them if the end is taken back)."""
        self.voice_started = False
        """The robot's first word went out: the end stands."""
        self._free = asyncio.Event()
        """Set while no pitched burst is open (the voice may start)."""
        self._free.set()

    async def watch(self, source: AudioSource, turn: int) -> BargeIn | None:
        """The person's words after the end (the detector's BargeIn), or None once the voice has started."""
        self.detector.reset(float(getattr(source, "position_ms", 0.0)))
        async with contextlib.aclosing(source.frames()) as frames:  # type: ignore[type-var]
            async for frame in frames:
                if self.voice_started:
                    return None
                self.frames.append(frame)
                verdict = self.detector.push(frame, turn)
                if verdict == PAUSE:
                    self._free.clear()
                elif verdict == RESUME:
                    self._free.set()
                elif verdict == BARGE_IN:
                    self._free.clear()  # for good: the reply is about to be dropped, its first word must not go out
                    return self.detector.detected
        return None

    async def voice_may_start(self) -> None:
        """Wait while a pitched burst is undecided (and until earliest_voice_ms); then the end stands (the voice
        starts)."""
        wait_s = (self.earliest_voice_ms - now_ms()) / 1000.0
        if wait_s > 0:
            await asyncio.sleep(wait_s)
        while not self._free.is_set():
            await self._free.wait()
        self.voice_started = True

    def end_stands(self) -> None:
        """The watch is over without words (the reply ended, or the mic did): the voice never waits again."""
        self.voice_started = True
        self._free.set()


class TakeBack:
    """Races one answer against the person going on; see the module doc."""

    def __init__(self, robot: Robot, min_speech_ms: int) -> None:
        self.robot = robot
        self.min_speech_ms = min_speech_ms
        self.first_word_after_end_ms = float(robot.config.ears.first_word_after_end_ms)
        self.current: EndWatch | None = None
        """The watch of the answer in flight (None between answers)."""
        self.heard: list[np.ndarray] = []
        """After a take-back: the frames read since the end, for the endpointer's next listen."""
        self._resting: asyncio.Task[None] | None = None
        """A dropped reply's gesture easing back to rest."""
        self.vad = make_vad(robot.config.ears)
        """The watch's own voice detector: the endpointer's must hear the frames after the end in order, once."""

    async def voice_may_start(self, turn: int) -> None:
        """Awaited by a reply's voice before its first word (the robot's turn_taking.voice_may_start)."""
        watch = self.current
        if watch is not None and turn == self.robot.turn:
            await watch.voice_may_start()

    def earliest_voice_ms(self, ended_at_ms: float, speech_end_at_ms: float | None) -> float:
        """now_ms before which the first word waits: first_word_after_end_ms after the end, but never past
        HELD_PAUSE_MS of silence after the person's last voiced frame (speech_end_at_ms; None: no such cap)."""
        floor_ms = ended_at_ms + self.first_word_after_end_ms
        return floor_ms if speech_end_at_ms is None else min(floor_ms, speech_end_at_ms + HELD_PAUSE_MS)

    async def answer(self, answering: Coroutine[Any, Any, TurnResult], turn: int,
                     speech_end_at_ms: float | None = None) -> TurnResult | None:
        """The answer's result; None when the person went on first (the answer was dropped, self.heard set).
        speech_end_at_ms: when the person's last voiced frame arrived (caps the first-word floor)."""
        robot = self.robot
        ears = robot.ears
        assert ears is not None
        if self._resting is not None:
            await self._resting
            self._resting = None
        ended_at_ms = now_ms()
        exchanges = len(robot.brain.history.exchanges)
        watch = self.current = EndWatch(BargeInDetector(self.vad, self.min_speech_ms),
                                        self.earliest_voice_ms(ended_at_ms, speech_end_at_ms))
        replying = asyncio.create_task(answering)
        watching = asyncio.create_task(watch.watch(ears.source, turn))
        try:
            try:
                await asyncio.wait({replying, watching}, return_when=asyncio.FIRST_COMPLETED)
            except asyncio.CancelledError:
                replying.cancel()
                watching.cancel()
                await asyncio.gather(replying, watching, return_exceptions=True)
                raise
            words = watching.result() if watching.done() and watching.exception() is None else None
            if words is None or replying.done():
                watch.end_stands()  # the watch ends at its next frame
                watching.cancel()
                await asyncio.gather(watching, return_exceptions=True)
                return await replying
        finally:
            self.current = None
        await self._drop(replying, turn, exchanges)
        self.heard = watch.frames
        ears.endpointer.take_back()
        robot.clock = TurnClock(turn, now_ms())
        robot.bus.emit(EndTakenBack(turn=turn, audio_ms=words.audio_ms,
                                    after_end_ms=round(watch.detector.onset_at_ms - ended_at_ms, 1)))
        return None

    async def _drop(self, replying: asyncio.Task[TurnResult], turn: int, exchanges: int) -> None:
        """Stop the answer: its request, its voice, its gesture; an exchange it already added leaves the history."""
        robot = self.robot
        replying.cancel()
        await asyncio.gather(replying, return_exceptions=True)
        out = robot.current_output
        if out is not None and out.turn == turn:
            self._resting = await out.withdraw()
        if len(robot.brain.history.exchanges) > exchanges:
            robot.brain.note_interrupted(turn, "", "", "")
