"""The paper's turn, sequential, on the same engines as the streaming robot (seed, section III-A).

Wait for 1 s of silence; transcribe; wait for the whole LLM reply; synthesise
the whole text; play it; then send the sentiment to the body. Each stage starts
only when the one before has finished, which is what the benchmark compares
the streaming pipeline against. It emits the same events, so its timings are
read the same way.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass, field

from botson.brain.brain import Brain
from botson.conversation import GESTURE_WAIT_S, Robot
from botson.ears.base import SpeechToText
from botson.ears.endpoint import Endpointer, make_vad
from botson.events import (
    AudioEnded,
    AudioStarted,
    FirstToken,
    ReplyDone,
    SentimentKnown,
    StageError,
    Transcript,
    TurnDone,
    now_ms,
)

PAPER_END_SILENCE_MS = 1000
"""The paper's end of speech: 'silent for at least one second'."""


@dataclass
class PaperTurn:
    """What one sequential turn heard and said (timings are read from the bus by the runner)."""

    turn: int
    transcript: str = ""
    reply: str = ""
    sentiment: str = ""
    gesture: str = ""
    errors: list[str] = field(default_factory=list)


class PaperPipeline:
    """The sequential loop, borrowing a built Robot's organs (same mic, STT, LLM, TTS, speaker, body)."""

    def __init__(self, robot: Robot, end_silence_ms: int = PAPER_END_SILENCE_MS) -> None:
        if robot.ears is None:
            raise ValueError("the paper pipeline needs a robot built with ears")
        ears = robot.config.ears
        self.robot = robot
        self.endpointer = Endpointer(
            make_vad(ears), end_silence_ms=end_silence_ms, min_speech_ms=ears.min_speech_ms,
            max_utterance_ms=ears.max_utterance_ms, no_speech_timeout_ms=ears.no_speech_timeout_ms,
            pre_roll_ms=ears.pre_roll_ms)
        self.brain = Brain(robot.profile, robot.brain.backends)
        """Its own history (the engines are shared with the robot's brain)."""
        self.stt: SpeechToText = getattr(robot.ears.stt, "stt", robot.ears.stt)
        """The plain recogniser: the paper transcribes only after the end (no eager wrapper)."""

    def new_conversation(self) -> None:
        """Start again from the pre-prompt."""
        self.brain.new_conversation()

    async def hear_and_reply(self, turn: int) -> PaperTurn | None:
        """One sequential turn; None when nobody spoke."""
        robot = self.robot
        assert robot.ears is not None
        utterance = await self.endpointer.listen(robot.ears.source, robot.bus.emit, turn)
        if utterance is None:
            return None
        result = PaperTurn(turn=turn)
        result.transcript = (await asyncio.to_thread(self.stt.transcribe, utterance.audio)).strip()
        robot.bus.emit(Transcript(turn=turn, text=result.transcript,
                                  recognition_ms=round(now_ms() - utterance.detected_at_ms, 1)))
        await self._think(result)
        await self._speak(result)
        await self._gesture(result)
        robot.bus.emit(TurnDone(turn=turn))
        return result

    async def _think(self, result: PaperTurn) -> None:
        """The whole reply, awaited; the sentiment is known only once the JSON is complete."""
        bus = self.robot.bus
        async for event in self.brain.respond(result.transcript or "...", result.turn):
            if isinstance(event, FirstToken | StageError):
                bus.emit(event)
            elif isinstance(event, ReplyDone):
                result.reply, result.sentiment = event.text, event.sentiment
        bus.emit(SentimentKnown(turn=result.turn, sentiment=result.sentiment))

    async def _speak(self, result: PaperTurn) -> None:
        """Synthesise the whole text, then play it with the mic muted."""
        robot = self.robot
        assert robot.ears is not None
        audio = await asyncio.to_thread(robot.tts.synthesize, result.reply)
        robot.ears.source.mute(True)

        def started() -> None:
            robot.bus.emit(AudioStarted(turn=result.turn, text=result.reply))

        try:
            await robot.speaker.play(audio, on_start=started)
        finally:
            robot.ears.source.mute(False)
        robot.bus.emit(AudioEnded(turn=result.turn))

    async def _gesture(self, result: PaperTurn) -> None:
        """Only now send the sentiment to the body, and wait for the gesture to finish."""
        robot = self.robot
        result.gesture = robot.profile.gesture_for(result.sentiment)
        if result.gesture and await robot.body.play(result.gesture, turn=result.turn):
            await robot.body.wait_idle(GESTURE_WAIT_S)
