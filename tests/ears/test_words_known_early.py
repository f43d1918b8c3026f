"""The end of a finished turn is decided as soon as its words are known: the early pause snapshot's transcript,
when it reads as finished, answers the end-of-turn decision and the final transcript, so the turn ends at the
policy's silence instead of when the tail's snapshot is transcribed (which is then not transcribed at all)."""

from __future__ import annotations

import asyncio
import concurrent.futures
from collections.abc import AsyncIterator
from pathlib import Path

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, write_wav
from botson.config import EarsConfig
from botson.ears import make_hearing
from botson.ears.eager import EagerTranscriber, _Snapshot, finished_before
from botson.ears.end_of_turn import JUDGE_AT_MS
from botson.ears.sources import WavSource
from botson.ears.stt import WhisperSTT
from botson.ears.testset import trim_silence
from botson.voice.tts import EspeakTTS

from .sounds import noise


class CountingSTT:
    """The real recogniser, counting its calls."""

    def __init__(self, stt: WhisperSTT) -> None:
        self.stt, self.name = stt, stt.name
        self.calls = 0

    def transcribe_raw(self, audio: Audio) -> str:
        """Count, then transcribe (Whisper's text as written)."""
        self.calls += 1
        return self.stt.transcribe_raw(audio)

    def transcribe(self, audio: Audio) -> str:
        """Count, then transcribe."""
        self.calls += 1
        return self.stt.transcribe(audio)


class WhisperPacedSource:
    """A WAV's frames, each only once every pause transcript started so far is done: as if the recogniser were
    faster than the audio (deterministic on a loaded machine). It is the eager transcriber's watcher."""

    name = "paced"

    def __init__(self, path: Path) -> None:
        self.inner = WavSource(path, realtime=False)
        self.pending: list[concurrent.futures.Future[str]] = []

    @property
    def position_ms(self) -> float:
        """Where the WAV is."""
        return self.inner.position_ms

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The next frame after the running transcripts."""
        async for frame in self.inner.frames():
            for future in self.pending:
                await asyncio.wait_for(asyncio.wrap_future(future), timeout=60.0)
            self.pending.clear()
            yield frame

    def pause_transcribing(self, _audio: Audio, text: concurrent.futures.Future[str]) -> None:
        """A snapshot started: the next frame waits for it."""
        self.pending.append(text)

    def speech_resumed(self) -> None:
        """Nothing to do."""

    def mute(self, muted: bool) -> None:
        """Never muted here."""

    def close(self) -> None:
        """Nothing held."""


async def test_a_finished_question_ends_at_the_policys_silence(tmp_path: Path, whisper: WhisperSTT) -> None:
    said = trim_silence(EspeakTTS("en-us", 160, 50).synthesize("Why is the sky blue?").resampled(SPEECH_RATE_HZ))
    heard = Audio.concat([Audio.silence(500), said, Audio.silence(2500)]).samples.astype(np.int32)
    room = noise(len(heard) / 16, -65.0, seed=3).samples  # a quiet room: the noise gate learns its floor from it
    path = write_wav(tmp_path / "question.wav", Audio(np.clip(heard + room, -32768, 32767).astype(np.int16),
                                                     SPEECH_RATE_HZ))
    source, stt, config = WhisperPacedSource(path), CountingSTT(whisper), EarsConfig()
    hearing = make_hearing(config, 800, source=source, stt=stt, short_end_silence_ms=200)  # type: ignore[arg-type]
    endpointer, eager = hearing.endpointer, hearing.stt
    assert isinstance(eager, EagerTranscriber) and endpointer.end_of_turn is not None
    endpointer.hook_pauses_early(config.pause_snapshot_ms, config.pause_quiet_db)  # as the turn loop does
    # the turn model answers in its thread, as in the loop (the policy's finished words do not wait for it)
    eager.watcher = source
    utterance = await endpointer.listen(source, lambda _event: None)
    assert utterance is not None
    assert utterance.end_detected_audio_ms - utterance.end_audio_ms == JUDGE_AT_MS, \
        "the early snapshot's words were known: the turn ends at 200 ms of silence, not a frame after the tail's"
    assert stt.calls == 1, "the tail's snapshot adds only silence to a finished transcript: not transcribed"
    text = eager.transcribe(utterance.audio)
    assert eager.last_reuse == "exact" and "sky" in text.lower() and stt.calls == 1
    endpointer.end_of_turn.close()
    eager.close()


def _heard(quiet_db: float) -> np.ndarray:
    """2 s of a -20 dBFS tone, then the endpointer's 200 ms silent tail: noise at quiet_db."""
    tone = (3277 * np.sin(2 * np.pi * 220 * np.arange(32000) / SPEECH_RATE_HZ)).astype(np.int16)
    return np.concatenate([tone, noise(200, quiet_db, seed=1).samples])


def _snapshot(samples: np.ndarray, text: str | None, spoken_after: bool = False) -> _Snapshot:
    """A snapshot of these samples whose transcript is text (None: still running)."""
    future: concurrent.futures.Future[str] = concurrent.futures.Future()
    if text is not None:
        future.set_result(text)
    return _Snapshot(samples, future, spoken_after)


def test_only_a_finished_earlier_transcript_of_the_same_pause_in_a_quiet_room_answers() -> None:
    heard, asked = _heard(-70.0), "Why is the sky blue?"
    early, tail = heard[: 2060 * 16], _snapshot(heard, None)
    assert finished_before([_snapshot(early, asked), tail]) == asked
    assert finished_before([_snapshot(early, "What is a word for happy"), tail]) is None, \
        "an unfinished-looking early transcript waits for the tail's"
    assert finished_before([_snapshot(early, None), tail]) is None
    assert finished_before([_snapshot(early, asked, spoken_after=True), tail]) is None, \
        "the person spoke after it: it is a prefix, not the utterance"
    assert finished_before([_snapshot(heard[: 1500 * 16], asked), tail]) is None, \
        "more than the silent tail after it: not the same pause"
    assert finished_before([tail]) is None
    noisy = _heard(-32.0)  # the speech 9 dB above the pause's noise: Whisper's words change with the tail
    assert finished_before([_snapshot(noisy[: 2060 * 16], asked), _snapshot(noisy, None)]) is None


def test_the_room_is_measured_once_per_snapshot_not_at_every_silent_frame() -> None:
    heard, asked = _heard(-70.0), "Why is the sky blue?"
    tail = _snapshot(heard, None)
    assert tail.room_clear is None
    assert finished_before([_snapshot(heard[: 2060 * 16], asked), tail]) == asked
    assert tail.room_clear is True, "the tail's SNR is kept on the snapshot"
    tail.samples = np.zeros_like(heard)  # what a second measurement would read as not clear
    assert finished_before([_snapshot(heard[: 2060 * 16], asked), tail]) == asked, "the kept answer is used"
