"""Speak a reply sentence by sentence: sentence N+1 is synthesised while sentence N plays.

The ears must not hear the robot: pass `mute` (e.g. `source.mute`) and it is
called with True before the first sentence plays and False after the last one
ends or playback is stopped, so the mic stays deaf through the gaps between
sentences too. AudioStarted/AudioEnded events carry the times the body needs
to start a gesture with the first word.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field

from botson.audio import Audio
from botson.events import LOUDNESS_FRAME_MS, AudioEnded, AudioStarted, Event, StageError, now_ms
from botson.voice.base import Speaker, TextToSpeech
from botson.voice.loudness import loudness
from botson.voice.text import speakable_chunks

AHEAD_SENTENCES = 2
"""Sentences synthesised ahead of the one playing (bounds memory on a 10,000-character reply)."""


@dataclass
class SpeechReport:
    """What happened when a text was spoken."""

    sentences: list[str] = field(default_factory=list)
    synth_ms: list[float] = field(default_factory=list)
    """Synthesis time of each sentence, milliseconds."""
    first_audio_ms: float | None = None
    """From say() to the first sample out, milliseconds (None if nothing played)."""
    audio_ms: float = 0.0
    """Length of the audio played, milliseconds."""
    stopped: bool = False
    audio: list[Audio] = field(default_factory=list)


class SentenceVoice:
    """A synthesizer and a speaker working as a two-stage pipeline over sentences."""

    def __init__(self, tts: TextToSpeech, speaker: Speaker, emit: Callable[[Event], object] | None = None,
                 turn: int = 0, mute: Callable[[bool], None] | None = None) -> None:
        self.tts, self.speaker, self.turn = tts, speaker, turn
        self._emit = emit or (lambda _event: None)
        self._mute = mute or (lambda _muted: None)
        self._stopped = False

    async def say(self, text: str) -> SpeechReport:
        """Speak the whole text; returns timings. Empty or unspeakable text plays nothing."""
        report = SpeechReport(sentences=speakable_chunks(text))
        self._stopped = False
        queue: asyncio.Queue[tuple[str, Audio] | None] = asyncio.Queue(AHEAD_SENTENCES)
        begin = now_ms()
        producer = asyncio.create_task(self._synthesise(report, queue))
        try:
            await self._play(report, queue, begin)
        finally:
            producer.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await producer
            self._mute(False)
        report.stopped = self._stopped
        return report

    def stop(self) -> None:
        """Barge-in: stop the sentence playing now and drop the rest."""
        self._stopped = True
        self.speaker.stop()

    async def _synthesise(self, report: SpeechReport, queue: asyncio.Queue[tuple[str, Audio] | None]) -> None:
        """Sentences to audio in a thread, staying AHEAD_SENTENCES ahead of playback."""
        for sentence in report.sentences:
            start = now_ms()
            try:
                audio = await asyncio.to_thread(self.tts.synthesize, sentence)
            except Exception as exc:  # noqa: BLE001 - skip the sentence, keep talking
                self._emit(StageError(turn=self.turn, stage="voice", message=f"{self.tts.name}: {exc}"))
                continue
            report.synth_ms.append(now_ms() - start)
            if len(audio.samples):
                await queue.put((sentence, audio))
        await queue.put(None)

    async def _play(self, report: SpeechReport, queue: asyncio.Queue[tuple[str, Audio] | None],
                    begin: float) -> None:
        """Play queued sentences in order until the end or stop()."""
        while not self._stopped and (item := await queue.get()) is not None:
            sentence, audio = item
            self._mute(True)

            levels = loudness(audio, LOUDNESS_FRAME_MS)

            def started(text: str = sentence, length_ms: float = audio.duration_ms, levels: list[float] = levels) -> None:
                if report.first_audio_ms is None:
                    report.first_audio_ms = now_ms() - begin
                self._emit(AudioStarted(turn=self.turn, text=text, audio_ms=round(length_ms, 1), loudness=levels))

            try:
                finished = await self.speaker.play(audio, on_start=started)
            except Exception as exc:  # noqa: BLE001 - a vanished speaker must not end the conversation
                self._emit(StageError(turn=self.turn, stage="speaker", message=str(exc)))
                self._emit(AudioEnded(turn=self.turn, stopped=True))
                self._stopped = True
                break
            report.audio.append(audio)
            report.audio_ms += audio.duration_ms
            self._emit(AudioEnded(turn=self.turn, stopped=not finished))
            if not finished:
                self._stopped = True


class MutedWhilePlaying:
    """A speaker that mutes an audio source during each playback (for callers without SentenceVoice)."""

    def __init__(self, speaker: Speaker, mute: Callable[[bool], None]) -> None:
        self.speaker, self._mute = speaker, mute
        self.name = f"muted-{speaker.name}"

    async def play(self, audio: Audio, on_start: Callable[[], None] | None = None) -> bool:
        """Mute, play, unmute (even on error)."""
        self._mute(True)
        try:
            return await self.speaker.play(audio, on_start)
        finally:
            self._mute(False)

    def stop(self) -> None:
        """Stop the playback."""
        self.speaker.stop()

    def close(self) -> None:
        """Release the speaker."""
        self.speaker.close()
