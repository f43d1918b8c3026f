"""Full-duplex turn-taking: the robot keeps listening while it speaks, and stops when the person talks.

Needs an echo-free mic (an echo canceller between the mic and the voice detector);
without one, the robot falls back to half duplex. The barge-in's audio, from just
before its onset, is replayed into the next listen, so the new utterance is heard
whole. What the history keeps of a cut reply is what the person heard of it (a
model is shown it marked as cut, or a small one not at all: brain.cut_replies). A
reply the person cut just after it started, within ears.rejoin_within_ms of their
last word, rejoins the turn (they were only pausing: turns/rejoin.py): their words
wait to be answered with the next utterance. So do the words of a reply they heard
no word of, if they went on within the same window; later, what they say is a new
turn, answered alone, and the history keeps the unanswered turn as asked, its empty
reply marked (brain.note_unanswered). rejoin_within_ms = 0: no rejoin, and the
no-word join has no time limit (as before the window).
"""

from __future__ import annotations

import asyncio
from typing import TYPE_CHECKING

import numpy as np

from botson.audio import Audio
from botson.conversation.reply import ReplyOutput
from botson.conversation.result import TurnResult
from botson.conversation.speculation import Speculator
from botson.conversation.turns.half_duplex import HalfDuplex
from botson.conversation.turns.rejoin import Unanswered, joins_unheard, rejoins
from botson.ears.bargein import BargeInDetector, ReplayedSource
from botson.ears.base import AudioSource, Utterance
from botson.ears.last_word import last_word_at_ms
from botson.events import (
    BargeIn,
    ReplyInterrupted,
    TurnDone,
    TurnRejoined,
    VoicePaused,
    VoiceResumed,
    now_ms,
)

if TYPE_CHECKING:
    from botson.conversation.robot import Robot


class FullDuplex(HalfDuplex):
    """Hear a whole turn, then speak while still listening: talking over the robot cuts its reply."""

    name = "full-duplex"

    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.carried: list[np.ndarray] = []
        """Frames the barge-in watch heard that the next listen must hear first."""
        self.unanswered: Unanswered | None = None
        """A turn whose reply was cut before the person heard any of it (within the window), or rejoined: its words
        wait."""
        self._paused: ReplyOutput | None = None
        self._last = Unanswered("")
        """The words and audio of the turn being answered."""
        self._answered: Utterance | None = None
        """The utterance being answered: when its last word ended is read from it only if the person cuts in."""

    @property
    def mutes_mic(self) -> bool:  # type: ignore[override]
        """False while the mic is echo-free; True once the echo stage gave up (a late reference): half duplex."""
        ears = self.robot.ears
        return ears is not None and not getattr(ears.source, "echo_free", True)

    def listening_source(self) -> AudioSource:
        """The mic, with what the barge-in watch already heard replayed first."""
        source = super().listening_source()
        carried, self.carried = self.carried, []
        return ReplayedSource(source, carried) if carried else source

    def detector(self) -> BargeInDetector:
        """The barge-in detector over the ears' voice detector (ears.barge_in_min_speech_ms of speech)."""
        ears = self.robot.ears
        assert ears is not None
        return BargeInDetector(ears.endpointer.vad, self.robot.config.ears.barge_in_min_speech_ms,
                               pre_roll_ms=getattr(ears.endpointer, "pre_roll_ms", 300))

    async def answer(self, utterance: Utterance, turn: int, speculator: Speculator | None = None) -> TurnResult:
        """Reply while the detector listens; a barge-in cuts the reply (half duplex once the mic hears the robot)."""
        ears = self.robot.ears
        assert ears is not None
        if self.mutes_mic:
            return await super().answer(utterance, turn, speculator)
        detector = self.detector()
        self._answered = utterance
        answering = asyncio.create_task(super().answer(utterance, turn, speculator))
        watching = asyncio.create_task(detector.watch(ears.source, self._pause, self._resume, turn))
        await asyncio.wait({answering, watching}, return_when=asyncio.FIRST_COMPLETED)
        barged = watching.result() if watching.done() and watching.exception() is None else None
        if barged is None:
            detector.stop()  # ends the watch at its next frame even if a cancel is lost on the way
            watching.cancel()
            await asyncio.gather(watching, return_exceptions=True)
            self._resume()  # a watch that ended (or failed) over a paused voice: the reply goes on, never hangs
            self.carried = detector.heard_frames()
            return await answering
        self.robot.bus.emit(barged)
        return await self._cut(answering, detector, barged, turn)

    async def _transcribe(self, audio: Audio, turn: int) -> str:
        """The transcript, after the words of a turn whose reply nobody heard (ears.rejoin_words: the two audios
        transcribed as one, or the two transcripts joined)."""
        before, self.unanswered = self.unanswered, None
        if before is not None and before.audio is not None and self.robot.config.ears.rejoin_words == "audio":
            joined = before.joined_audio(audio)
            text = await super()._transcribe(joined, turn)
            self._last = Unanswered(text, joined)
            return text
        text = await super()._transcribe(audio, turn)
        self._last = Unanswered(before.joined_text(text) if before else text,
                                before.joined_audio(audio) if before else audio)
        return self._last.text

    async def _cut(self, answering: asyncio.Task[TurnResult], detector: BargeInDetector, barged: BargeIn,
                   turn: int) -> TurnResult:
        """Stop the reply where the person heard it; keep the barge-in's audio for the next listen."""
        robot = self.robot
        out = robot.current_output if robot.current_output and robot.current_output.turn == turn else None
        if out is not None:  # first: a paused voice whose cancel got lost (3.11's wait_for) would hold the answer
            await out.voice.interrupt()
        answering.cancel()
        await asyncio.gather(answering, return_exceptions=True)
        self.carried, self._paused = detector.heard_frames(), None
        onset_at_ms, paused_at_ms = detector.onset_at_ms, detector.paused_at_ms or now_ms()
        if out is None:
            return self._cut_before_reply(turn, onset_at_ms, paused_at_ms)
        result = await out.cut(onset_at_ms, paused_at_ms)
        heard = out.voice.audio_so_far()
        if heard is not None and rejoins(self._last_word_at_ms(), onset_at_ms, self.robot.config.ears.rejoin_within_ms):
            result.rejoined = self._rejoin(heard, turn, onset_at_ms)
        elif not result.reply:
            self._unheard(turn, result.sentiment or self.robot.profile.fallback_sentiment, onset_at_ms)
        return result

    def _last_word_at_ms(self) -> float:
        """When the person's last word ended (not the VAD's last voiced frame: noise lengthens that)."""
        return last_word_at_ms(self._answered) if self._answered is not None else 0.0

    def _unheard(self, turn: int, sentiment: str, onset_at_ms: float) -> None:
        """The person heard no word of the reply: within ears.rejoin_within_ms of their last word their words wait
        for the rest (they were going on); later, they start a new turn and this one stays in the history, asked
        and unanswered."""
        if joins_unheard(self._last_word_at_ms(), onset_at_ms, self.robot.config.ears.rejoin_within_ms):
            self.unanswered = self._last
        else:
            self.robot.brain.note_unanswered(turn, self._last.text, sentiment)

    def _rejoin(self, heard: Audio, turn: int, onset_at_ms: float) -> bool:
        """The person was only pausing: the cut reply leaves the history, the turn's words wait for the rest."""
        self.robot.brain.history.drop_turn(turn)
        self.unanswered = self._last
        self.robot.bus.emit(TurnRejoined(turn=turn, after_end_ms=round(onset_at_ms - self._last_word_at_ms(), 1),
                                         heard_ms=round(heard.duration_ms, 1)))
        return True

    def _cut_before_reply(self, turn: int, onset_at_ms: float, paused_at_ms: float) -> TurnResult:
        """The person spoke before the reply had started: nothing was said (their words wait, or stay unanswered)."""
        robot = self.robot
        self._unheard(turn, robot.profile.fallback_sentiment, onset_at_ms)
        transcript = self._last.text
        robot.bus.emit(ReplyInterrupted(turn=turn, spoken="", reaction_ms=round(paused_at_ms - onset_at_ms, 1)))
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

