"""One realtime reply on its way out: its audio streamed to the speaker as it arrives, its events on the bus.

The events are the cascaded pipeline's (FirstToken, SentimentKnown,
AudioStarted, AudioEnded, ReplyDone) plus ReplyAudioArrived at the first
audio delta, so the record, the web page and the bench read both the same
way. pause() fades the voice out and holds its place (the barge-in detector heard
pitched speech starting), resume() goes on from there (it was a noise), barge_in() stops
the speaker, cancels the response and truncates the assistant's item at what was played,
so the model remembers what the person heard.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field

from botson.audio import Audio
from botson.brain.realtime import RealtimeSession
from botson.brain.realtime_protocol import ReplyAudio, ReplyFinished, SaidWords, Sentiment
from botson.events import (
    AudioEnded,
    AudioStarted,
    Event,
    FirstToken,
    ReplyAudioArrived,
    SentimentKnown,
    now_ms,
)
from botson.voice.base import Speaker


@dataclass
class RealtimeOutcome:
    """What the reply did: what was said (cut at a barge-in), its sentiment, whether it finished."""

    said: str = ""
    sentiment: str = ""
    status: str = ""
    played_ms: float = 0.0
    received_ms: float = 0.0
    audio: list[Audio] = field(default_factory=list)
    started_audio: bool = False

    @property
    def finished(self) -> bool:
        """True when the server completed the reply (or it was cut by the person)."""
        return self.status in ("completed", "cancelled")


class RealtimeReply:
    """Streams one response of a session to the speaker; on_sentiment starts the gesture."""

    def __init__(self, session: RealtimeSession, speaker: Speaker, emit: Callable[[Event], object], turn: int,
                 on_sentiment: Callable[[str], None]) -> None:
        self.session, self.speaker, self.emit, self.turn = session, speaker, emit, turn
        self.on_sentiment = on_sentiment
        self.outcome = RealtimeOutcome()
        self._chunks: asyncio.Queue[Audio | None] = asyncio.Queue()
        self._item = ""
        self._playing_since_ms = 0.0
        self._playing_ms = 0.0
        """Length of the stretch being played now (0 between stretches)."""
        self._cut = False
        self._go = asyncio.Event()
        """Clear while paused: playback waits."""
        self._go.set()
        self._paused_at_ms = 0.0
        """When the voice was last paused (monotonic), milliseconds."""

    async def run(self) -> RealtimeOutcome:
        """The whole reply; a BackendError (closed, timed out, refused) propagates after the speaker stops."""
        player = asyncio.create_task(self._play())
        try:
            await self._receive()
        finally:
            self._chunks.put_nowait(None)
            with contextlib.suppress(asyncio.CancelledError):
                await player
        return self.outcome

    async def _receive(self) -> None:
        """The session's parts → events, audio to the player."""
        first = True
        async for part in self.session.respond():
            if first:
                first = False
                self.emit(FirstToken(turn=self.turn))
            if isinstance(part, Sentiment) and not self.outcome.sentiment:
                self.outcome.sentiment = part.name
                self.emit(SentimentKnown(turn=self.turn, sentiment=part.name))
                self.on_sentiment(part.name)
            elif isinstance(part, ReplyAudio) and not self._cut:
                if not self._item:
                    self.emit(ReplyAudioArrived(turn=self.turn))
                self._item = part.item_id
                self.outcome.received_ms += part.audio.duration_ms
                self._chunks.put_nowait(part.audio)
            elif isinstance(part, SaidWords):
                self.outcome.said += part.text
            elif isinstance(part, ReplyFinished):
                self.outcome.status = "cancelled" if self._cut else part.status
                if not self._cut:
                    self.outcome.said = part.transcript or self.outcome.said

    async def _play(self) -> None:
        """Play chunks as they come, joining whatever queued up while the last one played."""
        while (audio := await self._chunks.get()) is not None:
            parts, ended = [audio], False
            while not self._chunks.empty():
                more = self._chunks.get_nowait()
                if more is None:
                    ended = True
                    break
                parts.append(more)
            await self._play_one(Audio.concat(parts))
            if ended:
                break
        if self.outcome.started_audio:
            self.emit(AudioEnded(turn=self.turn, stopped=self._cut))

    async def _play_one(self, audio: Audio) -> None:
        """One stretch of audio; the played time counts what went out even when stopped."""
        def started() -> None:
            self._playing_since_ms = now_ms()
            if not self.outcome.started_audio:
                self.outcome.started_audio = True
                self.emit(AudioStarted(turn=self.turn, text=self.outcome.said))

        self.outcome.audio.append(audio)
        while len(audio.samples):
            while not self._go.is_set():  # a resume and a new pause before this task ran: still paused
                await self._go.wait()
            if self._cut:  # cut between two stretches (or while paused): the rest is never heard
                return
            self._playing_ms = audio.duration_ms
            completed = await self.speaker.play(audio, on_start=started)
            self._playing_ms = 0.0
            if self._cut:
                return
            played = len(audio.samples) if completed else self._played_samples(audio)
            self.outcome.played_ms += 1000.0 * played / audio.sample_rate_hz
            if completed or self._go.is_set():  # ended, or stopped by something else than a pause
                return
            audio = Audio(audio.samples[played:], audio.sample_rate_hz)

    def _played_samples(self, audio: Audio) -> int:
        """Samples of the audio the speaker sent out before it was stopped."""
        return min(len(audio.samples), round(getattr(self.speaker, "played_s", 0.0) * audio.sample_rate_hz))

    def pause(self) -> None:
        """Fade the voice out now and hold its place (someone may be talking over it)."""
        if not self._cut and self._go.is_set():
            self._go.clear()
            self._paused_at_ms = now_ms()
            self.speaker.stop()

    def resume(self) -> None:
        """Go on where pause() stopped."""
        self._go.set()

    async def barge_in(self) -> None:
        """The person talked over the reply: stop the speaker, cancel, cut the item at what was played."""
        if self._cut:
            return
        self._cut = True
        heard_until_ms = now_ms() if self._go.is_set() else self._paused_at_ms  # a paused voice was silent since
        self._go.set()
        self.outcome.status = "cancelled"  # audio comes faster than real time: the response is often done already
        if self._playing_ms:
            self.outcome.played_ms += max(0.0, min(self._playing_ms, heard_until_ms - self._playing_since_ms))
        while not self._chunks.empty():  # what arrived but was not played yet is never played
            self._chunks.get_nowait()
        self.speaker.stop()
        self.outcome.said = _heard_part(self.outcome.said, self.outcome)
        await self.session.cancel(self._item, self.outcome.played_ms)


def _heard_part(said: str, outcome: RealtimeOutcome) -> str:
    """The words of the transcript so far in proportion to the audio played (what the person heard)."""
    words = said.split()
    share = min(1.0, outcome.played_ms / (outcome.received_ms or 1.0))
    return " ".join(words[: round(len(words) * share)])
