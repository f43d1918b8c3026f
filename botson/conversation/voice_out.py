"""The reply's voice: sentence N+1 is synthesised while sentence N plays."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from typing import Protocol

from botson.audio import Audio
from botson.events import LOUDNESS_FRAME_MS, AudioEnded, AudioStarted, Event, StageError
from botson.voice.base import Speaker, TextToSpeech
from botson.voice.loudness import loudness, without_lead_silence


class Mutable(Protocol):
    """What the voice mutes while it speaks (the mic in half-duplex)."""

    def mute(self, muted: bool) -> None:
        """While muted, the source gives silence."""
        ...


class VoicePipeline:
    """Synthesises sentence N+1 while sentence N plays; mutes the mic (if given) while speaking.

    A held pipeline synthesises but plays nothing until release() (a speculative reply).
    In full duplex, pause() fades it out when someone starts talking over it, resume()
    goes on mid-sentence after a mere noise, and interrupt() cuts it for good."""

    def __init__(self, tts: TextToSpeech, speaker: Speaker, emit: Callable[[Event], object], turn: int,
                 mic: Mutable | None, held: bool = False) -> None:
        self.tts, self.speaker, self.emit, self.turn, self.mic = tts, speaker, emit, turn, mic
        self._texts: asyncio.Queue[str | None] = asyncio.Queue()
        self._audio: asyncio.Queue[tuple[str, Audio] | None] = asyncio.Queue(maxsize=2)
        self._spoken: list[Audio] = []
        self._tasks: list[asyncio.Task[None]] = []
        self._released = asyncio.Event()
        if not held:
            self._released.set()
        self._go = asyncio.Event()
        """Clear while paused: playback waits."""
        self._go.set()
        self._interrupted = False
        self._offset = 0
        """Samples of the sentence being played that went out so far."""
        self._between_sentences = True
        """True while playback waits for the next sentence (an interrupt may cancel it there)."""
        self._said: list[tuple[str, float]] = []
        """Each sentence played, with the fraction of its audio that went out."""
        self.before_first: Callable[[], Awaitable[None]] | None = None
        """Awaited just before the first sentence plays (half duplex: not while the person may be going on)."""

    def start(self) -> None:
        """Start the synthesis and playback workers."""
        self._tasks = [asyncio.create_task(self._synthesise()), asyncio.create_task(self._play())]

    def say(self, text: str) -> None:
        """Queue a sentence."""
        if text.strip():
            self._texts.put_nowait(text)

    def release(self) -> None:
        """Let a held pipeline play what it synthesised, and the rest as it comes."""
        self._released.set()

    async def cancel(self) -> None:
        """Stop both workers; nothing more is synthesised or played (a dropped speculative reply)."""
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)

    async def finish(self) -> Audio | None:
        """Wait until everything queued was spoken; the whole reply's audio."""
        self._texts.put_nowait(None)
        await asyncio.gather(*self._tasks)
        return self.audio_so_far()

    def audio_so_far(self) -> Audio | None:
        """The reply's audio as it went out so far (None before the first sentence)."""
        return Audio.concat(self._spoken) if self._spoken else None

    async def _synthesise(self) -> None:
        """Text queue → audio queue, in a thread per sentence; the first sentence starts at its first sound."""
        first = True
        while (text := await self._texts.get()) is not None:
            audio = await self._synthesise_one(text)
            if audio is not None and len(audio.samples):
                audio, first = (without_lead_silence(audio) if first else audio), False
                await self._audio.put((text, audio))
        await self._audio.put(None)

    def pause(self) -> None:
        """Fade the voice out now and hold the rest (someone may be talking over it)."""
        self._go.clear()
        self.speaker.stop()

    def resume(self) -> None:
        """Go on where pause() stopped, mid-sentence."""
        self._go.set()

    async def interrupt(self) -> None:
        """Cut the reply for good (barge-in): the voice fades out, nothing more is synthesised or played."""
        self._interrupted = True
        self._go.set()
        self.speaker.stop()
        self._tasks[0].cancel()  # synthesis
        if self._between_sentences:
            self._tasks[1].cancel()  # nothing is playing: don't wait for a sentence that won't come
        await asyncio.gather(*self._tasks, return_exceptions=True)

    def spoken_text(self) -> str:
        """What the person heard: the sentences played whole, then the cut one's words in proportion to its audio."""
        words: list[str] = []
        for text, fraction in self._said:
            sentence = text.split()
            words += sentence if fraction >= 1.0 else sentence[: round(len(sentence) * fraction)]
        return " ".join(words)

    async def _synthesise_one(self, text: str) -> Audio | None:
        """One sentence's audio, tried three times (an engine's passing failure); None when it is skipped.

        Twice was not enough: in a 2,000-turn soak with 10% voice faults, 11 one-sentence replies failed
        both tries and the person heard nothing."""
        for attempt in ("retried", "retried again", "sentence skipped"):
            try:
                return await asyncio.to_thread(self.tts.synthesize, text)
            except Exception as exc:  # noqa: BLE001 - skip the sentence, keep talking
                self.emit(StageError(turn=self.turn, stage="voice", message=f"{exc} ({attempt})"))
        return None

    async def _play(self) -> None:
        """Audio queue → speaker (once released), muting the mic meanwhile."""
        await self._released.wait()
        while not self._interrupted and (item := await self._audio.get()) is not None:
            while not self._go.is_set():  # a resume and a new pause before this task ran: still paused
                await self._go.wait()
            if self.before_first is not None:
                wait, self.before_first = self.before_first, None
                await wait()
            if self._interrupted:
                break
            text, audio = item
            self._between_sentences = False
            self._mute(True)
            self._offset, stopped = 0, True
            try:
                stopped = await self._play_sentence(audio, text)
            finally:  # a cancelled reply (barge-in) still records what went out
                self._mute(False)
                self._said.append((text, self._offset / len(audio.samples)))
                self._spoken.append(Audio(audio.samples[: self._offset], audio.sample_rate_hz))
                self.emit(AudioEnded(turn=self.turn, stopped=stopped))
                self._between_sentences = True

    async def _play_sentence(self, audio: Audio, text: str) -> bool:
        """Play one sentence, pausing and resuming as told (self._offset: samples out); True if stopped early."""
        while True:
            piece = Audio(audio.samples[self._offset:], audio.sample_rate_hz)
            if await self._play_piece(piece, text if self._offset == 0 else ""):
                self._offset = len(audio.samples)
                return False
            played = round(getattr(self.speaker, "played_s", 0.0) * audio.sample_rate_hz)
            self._offset += min(len(piece.samples), played)
            if self._go.is_set() and not self._interrupted:
                return True  # stopped by something else than a pause (a failing speaker)
            while not self._go.is_set():  # (as in _play)
                await self._go.wait()
            if self._interrupted or self._offset >= len(audio.samples):
                return True

    async def _play_piece(self, audio: Audio, announce: str) -> bool:
        """One playback; AudioStarted at its first sample when announce is the sentence (with its length and
        loudness, for the gesture's timing and the face's mouth). True if it ended."""
        levels = loudness(audio, LOUDNESS_FRAME_MS) if announce else []

        def started() -> None:
            self.emit(AudioStarted(turn=self.turn, text=announce, audio_ms=round(audio.duration_ms, 1),
                                   loudness=levels))

        try:
            return await self.speaker.play(audio, on_start=started if announce else None)
        except Exception as exc:  # noqa: BLE001 - a vanished speaker must not end the conversation
            self.emit(StageError(turn=self.turn, stage="speaker", message=str(exc)))
            return False

    def _mute(self, muted: bool) -> None:
        """The robot must not hear itself."""
        if self.mic is not None:
            self.mic.mute(muted)
