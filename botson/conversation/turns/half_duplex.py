"""The paper's turn-taking: listen until the end of the turn, then answer with the mic muted.

With ears.speculative_reply the reply starts on the eager pause transcript during
the end silence and is shown only once the end is confirmed on the same audio.
When the person goes on after the end but before the voice starts, the end is taken
back (turns.take_back): the reply is dropped and the same utterance is heard on.
"""

from __future__ import annotations

import asyncio
from typing import TYPE_CHECKING

import numpy as np

from botson.audio import Audio
from botson.conversation.result import TurnResult
from botson.conversation.speculation import Speculator
from botson.conversation.turns.take_back import TakeBack
from botson.ears.bargein import ReplayedSource
from botson.ears.base import AudioSource, Utterance
from botson.ears.eager import EagerTranscriber
from botson.events import ListeningStarted, StageError, Transcript, now_ms

if TYPE_CHECKING:
    from botson.conversation.robot import Robot

NOTHING_HEARD_TEXT = "I didn't hear anything. Press the button when you want to talk."
NOT_UNDERSTOOD_TEXT = "Sorry, I didn't catch that. Could you say it again?"
SEQUENTIAL_PROFILES = frozenset({"paper"})
"""Profiles that reproduce the paper's sequential loop: never a speculative reply."""


class HalfDuplex:
    """Hear a whole turn, then speak with the mic muted: the robot cannot be interrupted."""

    name = "half-duplex"
    mutes_mic = True

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.speculative = can_speculate(robot)
        """Spoken turns start the reply on the pause transcript during the end silence."""
        if self.speculative and robot.ears is not None:
            # the pause transcript must be ready before the end
            settings = robot.config.ears
            robot.ears.endpointer.hook_pauses_early(settings.pause_snapshot_ms, settings.pause_quiet_db)
        self.take_back = can_take_back(robot)
        """Takes an end back when the person goes on before the voice starts (None: never)."""

    async def hear_and_reply(self, no_speech_ms: int | None = None) -> TurnResult | None:
        """One spoken turn (the robot's turn lock held); with no_speech_ms, nobody speaking ends it silently."""
        robot = self.robot
        turn = await robot.begin_turn()
        robot.bus.emit(ListeningStarted(turn=turn))
        heard: list[np.ndarray] = []  # after an end taken back: the frames since it (the utterance goes on)
        while True:
            speculator = Speculator(robot, turn) if self.speculative else None
            try:
                utterance = await self._listen(turn, speculator, no_speech_ms, heard)
                if utterance is None:
                    if no_speech_ms is None:
                        await robot.speak_only(NOTHING_HEARD_TEXT, turn)
                    else:
                        robot.turn -= 1  # nobody spoke: no turn was taken
                    return None
                if self.take_back is None or not self.mutes_mic:
                    return await self.answer(utterance, turn, speculator)
                result = await self.take_back.answer(self.answer(utterance, turn, speculator), turn,
                                                     utterance.speech_end_at_ms)
                if result is not None:
                    return result
                heard = self.take_back.heard
            finally:
                if speculator:
                    await speculator.discard()

    async def voice_may_start(self, turn: int) -> None:
        """Awaited before a reply's first word: not while the person may be going on after the end (take_back)."""
        if self.take_back is not None:
            await self.take_back.voice_may_start(turn)

    async def close(self) -> None:
        """Nothing runs between turns."""

    def listening_source(self) -> AudioSource:
        """Where the next utterance is heard: the mic."""
        assert self.robot.ears is not None
        return self.robot.ears.source

    async def _listen(self, turn: int, speculator: Speculator | None, no_speech_ms: int | None = None,
                      heard: list[np.ndarray] | None = None) -> Utterance | None:
        """The endpointer's next utterance (after a taken-back end: the same one, the frames heard since first);
        a speculator watches the eager pause transcripts meanwhile."""
        ears = self.robot.ears
        assert ears is not None
        eager = ears.stt if isinstance(ears.stt, EagerTranscriber) else None
        if eager and speculator:
            eager.watcher = speculator
        usual_ms = ears.endpointer.no_speech_timeout_ms
        if no_speech_ms is not None:
            ears.endpointer.no_speech_timeout_ms = no_speech_ms
        try:
            source = self.listening_source()
            source = ReplayedSource(source, heard) if heard else source
            return await ears.endpointer.listen(source, self.robot.bus.emit, turn)
        finally:
            ears.endpointer.no_speech_timeout_ms = usual_ms
            if eager and speculator:
                eager.watcher = None
                speculator.stop_listening()

    async def answer(self, utterance: Utterance, turn: int, speculator: Speculator | None = None) -> TurnResult:
        """Transcribe the utterance, then reply (with the speculative reply when it was made for this audio)."""
        robot = self.robot
        if robot.clock:
            robot.clock.zero_ms = utterance.speech_end_at_ms
        text = await self._transcribe(utterance.audio, turn)
        speculation = await speculator.take(utterance.audio, text) if speculator else None
        ready_ms = speculation.text_ready_at_ms if speculation else now_ms()
        robot.bus.emit(Transcript(turn=turn, text=text, at_ms=ready_ms,
                                  recognition_ms=round(max(0.0, ready_ms - utterance.detected_at_ms), 1)))
        if speculation:
            return await speculation.use()
        result = await robot.reply(text, turn) if text else await robot.reply(None, turn, NOT_UNDERSTOOD_TEXT)
        result.speculation = "dropped" if speculator and speculator.dropped else ""
        return result

    async def _transcribe(self, audio: Audio, turn: int) -> str:
        """Speech-to-text in a thread; a failing recogniser yields '' and an error event."""
        return await transcribe(self.robot, audio, turn)


async def transcribe(robot: Robot, audio: Audio, turn: int) -> str:
    """The robot's own recogniser on an utterance, in a thread; a failure yields '' and an error event."""
    ears = robot.ears
    assert ears is not None
    try:
        return (await asyncio.to_thread(ears.stt.transcribe, audio)).strip()
    except Exception as exc:  # noqa: BLE001 - the conversation goes on
        robot.bus.emit(StageError(turn=turn, stage="ears", message=str(exc)))
        return ""


def can_take_back(robot: Robot) -> TakeBack | None:
    """The take-back of an end for spoken turns: ears.take_back_min_speech_ms > 0, an endpointer that can go on,
    and not the paper's sequential profile."""
    ears = robot.ears
    min_speech_ms = robot.config.ears.take_back_min_speech_ms
    if (ears is None or min_speech_ms <= 0 or not hasattr(ears.endpointer, "take_back")
            or robot.profile.name in SEQUENTIAL_PROFILES):
        return None
    return TakeBack(robot, min_speech_ms)


def can_speculate(robot: Robot) -> bool:
    """True when ears.speculative_reply is on, eager transcription runs, and the profile is not sequential."""
    ears = robot.ears
    return (robot.config.ears.speculative_reply and ears is not None
            and isinstance(ears.stt, EagerTranscriber)
            and hasattr(ears.endpointer, "hook_pauses_early")
            and robot.profile.name not in SEQUENTIAL_PROFILES)
