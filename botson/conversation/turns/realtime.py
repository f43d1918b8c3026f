"""Realtime turn-taking: the person's audio streams to a speech-to-speech model, its spoken reply streams back.

Botson's ears still end the turn (the server's detector when configured);
the gesture starts when the sentiment arrives; the person's words (the
server's input transcription, else Botson's own recogniser) and the robot's
(the output transcript) go on the bus as the cascaded turn's events. A
session that cannot be reached, refuses the key, sends no audio or drops
before the reply is whole: the turn is answered by the cascaded brain
(the brain's fallbacks), and the exchange is kept for the next session.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.brain.realtime import RealtimeSession, RealtimeSettings
from botson.brain.realtime_protocol import instructions_for
from botson.brain.realtime_reply import RealtimeOutcome, RealtimeReply
from botson.brain.redact import redact
from botson.conversation.result import TurnResult
from botson.conversation.turns.half_duplex import (
    NOT_UNDERSTOOD_TEXT,
    NOTHING_HEARD_TEXT,
    transcribe,
)
from botson.ears.bargein import BargeInDetector, ReplayedSource
from botson.ears.base import AudioSource, Utterance
from botson.events import (
    ListeningStarted,
    ReplyDone,
    ReplyInterrupted,
    SentimentKnown,
    StageError,
    Transcript,
    TurnDone,
    VoicePaused,
    VoiceResumed,
    now_ms,
)

if TYPE_CHECKING:
    from botson.conversation.robot import Robot

HEARD_WAIT_S = 2.0
"""Longest wait after the reply for the server's transcript of the person, before Botson's own is used."""
GESTURE_WAIT_S = 12.0


class _StreamingSource:
    """The ears' source, each frame also sent up to the realtime session as it arrives."""

    def __init__(self, source: Any, session: RealtimeSession) -> None:
        self.source, self.session, self.name = source, session, source.name

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The source's frames, appended to the session's input buffer on the way."""
        async for frame in self.source.frames():
            await self.session.append(frame, SPEECH_RATE_HZ)
            yield frame

    def mute(self, muted: bool) -> None:
        """As the source."""
        self.source.mute(muted)

    def close(self) -> None:
        """As the source."""
        self.source.close()


class Realtime:
    """Turns with a realtime model; the cascaded pipeline answers whenever it cannot.

    With full duplex (ears.duplex and an echo-free mic, as for the cascaded turn) the mic stays
    open while the reply plays and the barge-in detector watches it: the person cutting in
    cancels the response, stops the speaker and truncates the item at what was played; their
    words (the detector's pre-roll onward) go up to the session as the next turn's audio."""

    name = "realtime"
    speculative = False

    def __init__(self, robot: Robot, settings: RealtimeSettings) -> None:
        from botson.conversation.turns.choose import turn_taking_for
        from botson.conversation.turns.full_duplex import FullDuplex

        self.robot = robot
        source = robot.ears.source if robot.ears is not None else None
        self.full_duplex = turn_taking_for(robot.config, robot.profile, source) is FullDuplex
        """The mic stays open while the reply plays (a barge-in cuts it)."""
        self.carried: list[np.ndarray] = []
        """Frames the barge-in detector heard that the next turn must hear (and send up) first."""
        names = robot.profile.sentiment_names
        self.session = RealtimeSession(settings, instructions_for(robot.profile.preprompt, names, settings.sentiment),
                                       names)
        self.current: RealtimeReply | None = None
        """The reply being spoken (barge_in() cuts it)."""
        self._conversation = ""

    @property
    def mutes_mic(self) -> bool:
        """Half duplex unless full duplex is on and the echo stage has not given up (a late reference)."""
        ears = self.robot.ears
        return not (self.full_duplex and ears is not None and getattr(ears.source, "echo_free", False))

    def listening_source(self) -> AudioSource:
        """The mic, with what the barge-in detector already heard replayed first."""
        assert self.robot.ears is not None
        carried, self.carried = self.carried, []
        source = self.robot.ears.source
        return ReplayedSource(source, carried) if carried else source

    async def hear_and_reply(self, no_speech_ms: int | None = None) -> TurnResult | None:
        """One spoken turn: stream it up, then the realtime reply (or the cascaded one); with no_speech_ms
        (hands-free), nobody speaking within it ends the turn silently."""
        robot = self.robot
        turn = await robot.begin_turn()
        robot.bus.emit(ListeningStarted(turn=turn))
        connected = await self._open(turn)
        ears = robot.ears
        assert ears is not None
        usual_ms = ears.endpointer.no_speech_timeout_ms
        if no_speech_ms is not None:
            ears.endpointer.no_speech_timeout_ms = no_speech_ms
        try:
            utterance = await ears.endpointer.listen(_StreamingSource(self.listening_source(), self.session),
                                                     robot.bus.emit, turn)
        finally:
            ears.endpointer.no_speech_timeout_ms = usual_ms
        if utterance is None:
            await self.session.clear_input()
            if no_speech_ms is None:
                await robot.speak_only(NOTHING_HEARD_TEXT, turn)
            return None
        if robot.clock:
            robot.clock.zero_ms = utterance.speech_end_at_ms
        if connected:
            feeder = self._keep_streaming(ears.source)
            try:
                result = await self._realtime_turn(utterance, turn)
            finally:
                if feeder is not None:
                    feeder.cancel()
                    await asyncio.gather(feeder, return_exceptions=True)
            if result is not None:
                return result
        return await self._cascaded_turn(utterance, turn)

    def _keep_streaming(self, source: Any) -> asyncio.Task[None] | None:
        """With the server's turn detection, the mic goes on streaming after Botson's own end of turn
        (which may come sooner), so the server hears the silence it needs to end the turn itself."""
        if self.session.settings.turn_detection == "botson":
            return None

        async def stream() -> None:
            async for _frame in _StreamingSource(source, self.session).frames():
                pass

        return asyncio.create_task(stream())

    async def barge_in(self) -> None:
        """The person talks over the reply: cut it where it was heard."""
        if self.current is not None:
            await self.current.barge_in()

    async def close(self) -> None:
        """Close the session."""
        await self.session.close()

    async def _open(self, turn: int) -> bool:
        """The session for this conversation (a new conversation starts a new one); False when it cannot open."""
        if self._conversation != self.robot.conversation_id:
            self._conversation = self.robot.conversation_id
            await self.session.close()
            self.session.forget()
        try:
            await self.session.open()
            return True
        except Exception as exc:  # noqa: BLE001 - the cascaded pipeline answers this turn
            self.robot.bus.emit(StageError(turn=turn, stage="brain", message=redact(f"{self.session.name}: {exc}")))
            return False

    async def _realtime_turn(self, utterance: Utterance, turn: int) -> TurnResult | None:
        """The model's reply, spoken as it comes; None when it failed before it was whole."""
        robot = self.robot
        result = TurnResult(turn=turn, transcript="")
        gestures: list[asyncio.Task[bool]] = []

        def on_sentiment(name: str) -> None:
            result.gesture = robot.gesture_for(name)
            gestures.append(asyncio.create_task(robot.play_gesture(result.gesture, turn)))

        reply = self.current = RealtimeReply(self.session, robot.speaker, robot.bus.emit, turn, on_sentiment)
        muted = self.mutes_mic
        _mute(robot, muted)
        watching = None if muted else asyncio.create_task(self._watch(reply, turn))
        try:
            outcome = await reply.run()
        except Exception as exc:  # noqa: BLE001 - dropped, refused, silent: the cascaded brain answers
            await self._failed(reply.outcome, exc, turn)
            await _settle(gestures)
            return None
        finally:
            self.current = None
            if watching is not None:
                watching.cancel()
                await asyncio.gather(watching, return_exceptions=True)
            _mute(robot, False)
        result.interrupted = outcome.status == "cancelled"
        return await self._finish(utterance, turn, outcome, result, gestures)

    async def _watch(self, reply: RealtimeReply, turn: int) -> None:
        """While the reply plays: the person cutting in cuts it (cancel, stop, truncate); what the detector
        heard is kept for the next turn either way."""
        ears = self.robot.ears
        assert ears is not None
        detector = BargeInDetector(ears.endpointer.vad, self.robot.config.ears.barge_in_min_speech_ms,
                                   pre_roll_ms=getattr(ears.endpointer, "pre_roll_ms", 300))
        try:
            barged = await detector.watch(ears.source, lambda: self._pause(reply, turn), lambda: self._resume(reply, turn),
                                          turn=turn)
        finally:
            self.carried = detector.heard_frames()
        if barged is None:
            return
        self.robot.bus.emit(barged)
        await reply.barge_in()
        self.robot.bus.emit(ReplyInterrupted(turn=turn, spoken=reply.outcome.said,  # the heard part, once cut
                                             reaction_ms=round(now_ms() - detector.onset_at_ms, 1)))

    def _pause(self, reply: RealtimeReply, turn: int) -> None:
        """Someone may be talking over the reply: fade it out and hold its place (the cut may follow)."""
        reply.pause()
        self.robot.bus.emit(VoicePaused(turn=turn, onset_at_ms=now_ms()))

    def _resume(self, reply: RealtimeReply, turn: int) -> None:
        """It was a noise: the reply goes on where it paused."""
        reply.resume()
        self.robot.bus.emit(VoiceResumed(turn=turn))

    async def _failed(self, outcome: RealtimeOutcome, exc: Exception, turn: int) -> None:
        """Say in the record what the person heard before the failure; close the broken session."""
        heard = f"; the person heard {outcome.played_ms:.0f} ms: {outcome.said!r}" if outcome.started_audio else ""
        message = redact(f"{self.session.name}: {exc}{heard}; the cascaded brain answers")
        self.robot.bus.emit(StageError(turn=turn, stage="brain", message=message))
        await self.session.close()

    async def _finish(self, utterance: Utterance, turn: int, outcome: RealtimeOutcome, result: TurnResult,
                      gestures: list[asyncio.Task[bool]]) -> TurnResult:
        """The person's words, ReplyDone, the gesture's end, TurnDone: the cascaded turn's closing events."""
        robot = self.robot
        heard = await self._heard(utterance, turn)
        said = _without_tag(outcome.said, robot.profile.sentiment_names) \
            if self.session.settings.sentiment == "prefix" else outcome.said
        sentiment = outcome.sentiment or robot.profile.fallback_sentiment
        if not outcome.sentiment:
            robot.bus.emit(SentimentKnown(turn=turn, sentiment=sentiment))
        repaired = [f"cut by the person after {outcome.played_ms:.0f} ms"] if outcome.status == "cancelled" else []
        robot.bus.emit(ReplyDone(turn=turn, text=said, sentiment=sentiment, model=self.session.name,
                                 repaired=repaired))
        self.session.remember(heard, said)
        await _settle(gestures)
        if gestures:
            await robot.body.wait_idle(GESTURE_WAIT_S)
        result.transcript, result.reply, result.sentiment, result.repaired = heard, said, sentiment, repaired
        audio = Audio.concat(outcome.audio) if outcome.audio else None
        result.audio_path = robot.save_reply_audio(audio, turn)
        done_at = now_ms()
        result.timings_ms = robot.clock.timings_ms(done_at) if robot.clock else {}
        robot.bus.emit(TurnDone(turn=turn, at_ms=done_at, timings_ms=result.timings_ms,
                                audio_path=result.audio_path))
        return result

    async def _heard(self, utterance: Utterance, turn: int) -> str:
        """The person's words: the server's input transcription, else Botson's own recogniser."""
        text = await self.session.heard_words(HEARD_WAIT_S)
        at_ms = self.session.heard_at_ms.get(self.session.last_user_item, now_ms())
        if not text:
            text = await self._transcribe(utterance.audio, turn)
            at_ms = now_ms()
        self.robot.bus.emit(Transcript(turn=turn, text=text, at_ms=at_ms))
        return text

    async def _cascaded_turn(self, utterance: Utterance, turn: int) -> TurnResult:
        """This turn answered by the cascaded pipeline; the exchange is kept for the realtime session."""
        text = await self._transcribe(utterance.audio, turn)
        self.robot.bus.emit(Transcript(turn=turn, text=text))
        robot = self.robot
        result = await robot.reply(text, turn) if text else await robot.reply(None, turn, NOT_UNDERSTOOD_TEXT)
        self.session.remember(text, result.reply)
        return result

    async def _transcribe(self, audio: Audio, turn: int) -> str:
        """Botson's own recogniser, in a thread."""
        return await transcribe(self.robot, audio, turn)


def _mute(robot: Robot, muted: bool) -> None:
    """Half duplex: the robot must not hear itself."""
    if robot.ears is not None:
        robot.ears.source.mute(muted)


def _without_tag(said: str, names: list[str]) -> str:
    """The transcript without a spoken sentiment word at its start (the prefix way)."""
    head, _, rest = said.strip().partition(" ")
    return rest if head.strip(".,:!;[]").lower() in names else said


async def _settle(tasks: list[asyncio.Task[bool]]) -> None:
    """Wait for the gesture tasks (a failing body was already reported)."""
    with contextlib.suppress(Exception):
        await asyncio.gather(*tasks, return_exceptions=True)


def realtime_factory(settings: RealtimeSettings) -> Callable[[Robot], Realtime]:
    """A turn-taking factory (Robot -> strategy) for this realtime model."""
    return lambda robot: Realtime(robot, settings)
