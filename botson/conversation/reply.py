"""One reply's way out: the bus, the voice and the body, overlapped; a held one shows nothing yet."""

from __future__ import annotations

import asyncio
from functools import partial
from typing import TYPE_CHECKING

from botson.conversation.result import TurnResult
from botson.conversation.timed_gesture import SpeechTimedGesture
from botson.conversation.voice_out import VoicePipeline
from botson.events import (
    AudioStarted,
    Event,
    ReplyDone,
    ReplyInterrupted,
    ReplySentence,
    SentimentKnown,
    TurnDone,
    now_ms,
)
from botson.voice.speakers import FADE_MS

if TYPE_CHECKING:
    from botson.conversation.robot import Robot

GESTURE_WAIT_S = 12.0
"""Longest wait for a gesture to finish at the end of a turn, seconds."""


class ReplyOutput:
    """One reply's way out: the bus, the voice and the body. A held one shows nothing until release()."""

    def __init__(self, robot: Robot, turn: int, transcript: str, held: bool = False) -> None:
        self.robot, self.turn = robot, turn
        self.result = TurnResult(turn=turn, transcript=transcript)
        self._held: list[Event] | None = [] if held else None
        self._sentiment: str | None = None
        self._chosen = ""
        """The gesture the model chose (profiles with a Gesture field), '' for the sentiment's."""
        self._gesture_task: asyncio.Task[bool] | None = None
        self._timed: SpeechTimedGesture | None = None
        """The gesture's loop and cut to the speech (body.timed_to_speech)."""
        self.voice = VoicePipeline(robot.tts, robot.speaker, self.emit, turn, robot.mic_to_mute(), held=held)
        self.voice.before_first = self._floor_free
        self.voice.start()
        if not held:
            robot.current_output = self

    @property
    def held(self) -> bool:
        """True until release(): events wait in a buffer, the voice synthesises but does not play."""
        return self._held is not None

    def emit(self, event: Event) -> None:
        """To the bus, or into the buffer while held."""
        if isinstance(event, AudioStarted) and self._timed:
            self._timed.sentence_started(event.audio_ms)
        if self._held is None:
            self.robot.bus.emit(event)
        else:
            self._held.append(event)

    def take(self, event: Event) -> None:
        """One brain event: emitted; the sentiment starts the gesture, a sentence goes to the voice."""
        self.emit(event)
        if isinstance(event, SentimentKnown) and self._sentiment is None:
            self._sentiment, self._chosen = event.sentiment, event.gesture
            if not self.held:
                self._start_gesture()
        elif isinstance(event, ReplySentence):
            self.voice.say(event.text)
        elif isinstance(event, ReplyDone):
            self.result.reply, self.result.sentiment = event.text, event.sentiment
            self.result.repaired = event.repaired

    def release(self) -> None:
        """Show what was held: its events on the bus (in order, at their real times), the gesture, the voice."""
        held, self._held = self._held or [], None
        for event in held:
            self.robot.bus.emit(event)
        if self._sentiment is not None:
            self._start_gesture()
        self.voice.release()
        self.robot.current_output = self

    def _start_gesture(self) -> None:
        """The gesture for the reply's sentiment, in a task of its own; timed to speech, it waits for the words."""
        gesture = self.robot.gesture_for(self._sentiment or "")
        chosen = self._chosen if self._chosen and self.robot.gesture_mode == "sentiment" else ""
        if chosen:
            gesture, play = self.robot.chosen_gesture(chosen, gesture, self.turn)
        else:
            play = self.robot.play_gesture(gesture, self.turn)
        self.result.gesture = gesture
        if gesture and self.robot.config.body.timed_to_speech:
            play.close()  # the words start it (AudioStarted), fitted to each sentence's audio
            self._timed = SpeechTimedGesture(self.robot.body, partial(self.robot.play_fitted, chosen, gesture,
                                                                      self.turn))
            return
        self._gesture_task = asyncio.create_task(play)

    async def finish(self) -> TurnResult:
        """Wait for the voice and the gesture, save the audio, time the turn and announce TurnDone."""
        audio = await self.voice.finish()
        if self._gesture_task:
            await self._gesture_task
        if self._timed:
            await self._timed.voice_ended()
        if self._gesture_task or self._timed:
            await self.robot.body.wait_idle(GESTURE_WAIT_S)
        return self._done(audio)

    async def cut(self, onset_at_ms: float, paused_at_ms: float) -> TurnResult:
        """Barge-in: the voice is cut, the body eases to rest, and only what was heard counts as said."""
        robot = self.robot
        await self.voice.interrupt()
        if self._gesture_task:
            await self._gesture_task
        if self._timed:
            await self._timed.voice_ended()
        await robot.play_rest(self.turn)
        spoken = self.voice.spoken_text()
        sentiment = self.result.sentiment or self._sentiment or robot.profile.fallback_sentiment
        robot.brain.note_interrupted(self.turn, self.result.transcript, spoken, sentiment)
        self.result.reply, self.result.sentiment, self.result.interrupted = spoken, sentiment, True
        reaction_ms = round(paused_at_ms + FADE_MS - onset_at_ms, 1)
        self.emit(ReplyInterrupted(turn=self.turn, spoken=spoken, reaction_ms=reaction_ms))
        return self._done(self.voice.audio_so_far())

    def _done(self, audio: object) -> TurnResult:
        """Save the reply's audio, time the turn and announce TurnDone."""
        robot = self.robot
        if robot.current_output is self:
            robot.current_output = None
        self.result.audio_path = robot.save_reply_audio(audio, self.turn)  # type: ignore[arg-type]
        done_at = now_ms()
        self.result.timings_ms = robot.clock.timings_ms(done_at) if robot.clock else {}
        robot.bus.emit(TurnDone(turn=self.turn, at_ms=done_at, timings_ms=self.result.timings_ms,
                                audio_path=self.result.audio_path))
        return self.result

    async def _floor_free(self) -> None:
        """Before the first word: wait while the person may still be going on (see turns.take_back)."""
        wait = getattr(self.robot.turn_taking, "voice_may_start", None)
        if wait is not None:
            await wait(self.turn)

    async def withdraw(self) -> asyncio.Task[None] | None:
        """The end of the turn was taken back before the voice started: nothing more of this reply is shown, and a
        gesture it started eases back to rest (the task returned: the ears go on listening meanwhile)."""
        await self.voice.cancel()
        if self.robot.current_output is self:
            self.robot.current_output = None
        if self._gesture_task is not None:
            self._gesture_task.cancel()
            await asyncio.gather(self._gesture_task, return_exceptions=True)
            self._gesture_task = None
            return asyncio.create_task(self.robot.play_rest(self.turn))
        return None

    async def cancel(self) -> None:
        """Throw a held reply away: its voice stops, its buffer is never shown."""
        self._held = []
        await self.voice.cancel()
