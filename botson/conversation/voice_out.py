"""The reply's voice: sentence N+1 is synthesised while sentence N plays."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Protocol

from botson.audio import Audio
from botson.events import AudioEnded, AudioStarted, Event, StageError
from botson.voice.base import Speaker, TextToSpeech


class Mutable(Protocol):
    """What the voice mutes while it speaks (the mic in half-duplex)."""

    def mute(self, muted: bool) -> None:
        """While muted, the source gives silence."""
        ...


class VoicePipeline:
    """Synthesises sentence N+1 while sentence N plays; mutes the mic (if given) while speaking.

    A held pipeline synthesises but plays nothing until release() (a speculative reply)."""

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
        return Audio.concat(self._spoken) if self._spoken else None

    async def _synthesise(self) -> None:
        """Text queue → audio queue, in a thread per sentence."""
        while (text := await self._texts.get()) is not None:
            try:
                audio = await asyncio.to_thread(self.tts.synthesize, text)
            except Exception as exc:  # noqa: BLE001 - skip the sentence, keep talking
                self.emit(StageError(turn=self.turn, stage="voice", message=str(exc)))
                continue
            if len(audio.samples):
                await self._audio.put((text, audio))
        await self._audio.put(None)

    async def _play(self) -> None:
        """Audio queue → speaker (once released), muting the mic meanwhile."""
        await self._released.wait()
        while (item := await self._audio.get()) is not None:
            text, audio = item
            self._mute(True)

            def started(sentence: str = text) -> None:
                self.emit(AudioStarted(turn=self.turn, text=sentence))

            try:
                completed = await self.speaker.play(audio, on_start=started)
            except Exception as exc:  # noqa: BLE001 - a vanished speaker must not end the conversation
                self.emit(StageError(turn=self.turn, stage="speaker", message=str(exc)))
                completed = False
            finally:
                self._mute(False)
            self._spoken.append(audio)
            self.emit(AudioEnded(turn=self.turn, stopped=not completed))

    def _mute(self, muted: bool) -> None:
        """The robot must not hear itself."""
        if self.mic is not None:
            self.mic.mute(muted)
