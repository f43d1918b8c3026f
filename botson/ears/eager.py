"""Eager transcription: recognise the utterance so far during each pause, so the text is ready at the end.

The endpointer calls on_pause(audio) when a pause reaches pause_hook_ms (half the
end silence); that audio is exactly the utterance it will return if the person
stops there. A worker thread transcribes it at once; a newer pause gets its own
worker rather than queueing behind a snapshot the person has already spoken past. When the end of speech is confirmed (end_silence_ms
later) transcribe() finds the same audio and returns the result that was
computed (or is finishing) during the silence; a snapshot taken before the endpointer's
TAIL_MS of silence counts as the same audio while nothing but silence followed it. If the person spoke again, the
snapshot is a prefix of the final audio: with reuse_prefix only the rest is
transcribed and the texts joined; otherwise the whole utterance is.

A watcher (the turn loop's speculative reply) can follow the pause transcripts:
pause_transcribing(audio, future) as each starts, speech_resumed() when the person
speaks again after a pause. Both are called on the endpointer's (event loop's) thread.

End of turn: attached to an endpointer with an end_of_turn decision, pause_text()
gives it the newest pause transcript to read the last words of: with an early pause hook, the
snapshot at TAIL_MS (taken as the decision starts), unless an early snapshot of the same pause is
ready, reads as a finished turn and the speech stands clear of the room (EARLY_WORDS_MIN_SNR_DB). Then the
words are known before TAIL_MS (what follows the early snapshot is silence or the VAD's hangover), the turn
ends at the policy's silence instead of some 100-170 ms later when the tail's transcript arrives, and the
tail's snapshot is not transcribed at all.
Adaptive end (words only): attached to an endpointer with a short end silence, turn_finished()
tells it whether the newest pause transcript reads as a finished turn
(looks_finished), so the turn can end before the full end silence.
"""

from __future__ import annotations

import concurrent.futures
import threading
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.base import SpeechToText
from botson.ears.endpoint import HANGOVER_MAX_MS, TAIL_MS, Endpointer
from botson.ears.prosody import snr_db
from botson.ears.transcript import without_looped_tail
from botson.ears.turn import Verdict, words_verdict

WORKERS = 2
"""Snapshots that may run at once (the newest must not wait for a stale one)."""
MIN_REST_MS = 300
"""A remainder shorter than this after a reused prefix holds no words: skip it."""
EARLY_WORDS_MIN_SNR_DB = 20.0
"""The early snapshot's finished words decide only when the speech stands this far above the pause after it
(prosody.snr_db over the tail's TAIL_MS of silence). In noise, 100 ms more silence changes Whisper's words
('Do you know?' against 'You know'). Chosen on the tuning part of the turn set (`botson eval ears --turns`):
the lowest gate that added no split there; docs/latency.md, "Session 8"."""


class PauseWatcher(Protocol):
    """Follows the pause transcripts of one listen() (see EagerTranscriber.watcher)."""

    def pause_transcribing(self, audio: Audio, text: concurrent.futures.Future[str]) -> None:
        """A pause snapshot started transcribing; text resolves to its transcript."""
        ...

    def speech_resumed(self) -> None:
        """The person spoke again after the pause: the snapshots so far are stale."""
        ...


@dataclass
class _Snapshot:
    """One pause's audio and the transcription running on it."""

    samples: np.ndarray
    future: concurrent.futures.Future[str]
    spoken_after: bool = False
    """The person spoke again after this snapshot (it is a prefix of the utterance, not the utterance)."""
    room_clear: bool | None = None
    """clear_of_room(samples), computed once (None: not yet): the decision asks at every silent frame."""

    def clear_of_room(self) -> bool:
        """Whether this snapshot's speech stands clear of the pause after it (cached: the samples never change)."""
        if self.room_clear is None:
            self.room_clear = clear_of_room(self.samples)
        return self.room_clear


class EagerTranscriber:
    """Wraps a recogniser; transcribes during pauses and reuses the work when the turn ends."""

    def __init__(self, stt: SpeechToText, reuse_prefix: bool = False, wait_for_text: bool = False) -> None:
        self.stt = stt
        self.wait_for_text = wait_for_text
        """turn_finished() waits for the pause transcript instead of answering False (faster-than-real-time eval)."""
        self.name = f"eager-{stt.name}"
        self.reuse_prefix = reuse_prefix
        self._pool = concurrent.futures.ThreadPoolExecutor(WORKERS, thread_name_prefix="eager-stt")
        self._snapshots: list[_Snapshot] = []
        self._lock = threading.Lock()
        self.last_reuse = "none"
        """How the last transcribe() was served: 'exact', 'prefix' or 'none' (for measurement)."""
        self.watcher: PauseWatcher | None = None
        """Told about each pause transcript and each resumption (None: nobody watches)."""

    def attach(self, endpointer: Endpointer) -> EagerTranscriber:
        """Have the endpointer report pauses to this transcriber (and ask it whether a turn is finished)."""
        endpointer.on_pause = self.on_pause
        endpointer.on_resume = self.on_resume
        if endpointer.end_of_turn is not None:
            endpointer.end_of_turn.words = self.pause_text
        elif endpointer.short_end_silence_ms:
            endpointer.turn_finished = self.turn_finished
        return self

    def pause_text(self) -> str | None:
        """The newest pause transcript as Whisper wrote it (a looped tail kept: the decision reads it as doubt),
        or None while it is not ready (waits for it with wait_for_text). While it runs, an earlier snapshot of
        the same pause that is ready and reads as a finished turn answers (finished_before)."""
        with self._lock:
            snapshots = list(self._snapshots)
        newest = snapshots[-1] if snapshots else None
        if newest is None or newest.future.cancelled():
            return None
        if newest.future.done() or self.wait_for_text:
            return _text(newest)
        return finished_before(snapshots)

    def turn_finished(self) -> bool:
        """True when the newest pause transcript is ready and reads as a finished turn."""
        with self._lock:
            newest = self._snapshots[-1] if self._snapshots else None
        if newest is None or newest.future.cancelled():
            return False
        if not (newest.future.done() or self.wait_for_text):
            return False
        try:
            return looks_finished(newest.future.result())
        except Exception:  # noqa: BLE001 - a failed pause transcript just means: wait the full silence
            return False

    def on_pause(self, audio: Audio) -> None:
        """Start transcribing the utterance so far; drop older snapshots not started yet."""
        samples = audio.samples
        with self._lock:
            if self._snapshots and not _is_prefix(self._snapshots[-1].samples, samples):
                self._snapshots.clear()
            if self._snapshots and _finished_and_covers(self._snapshots[-1], samples) and clear_of_room(samples):
                return  # the words are known and only silence came since: nothing new to transcribe
            for old in self._snapshots:
                old.future.cancel()
            self._snapshots = [s for s in self._snapshots if not s.future.cancelled()]
            future = self._pool.submit(getattr(self.stt, "transcribe_raw", self.stt.transcribe), audio)
            self._snapshots.append(_Snapshot(samples, future))
        if self.watcher is not None:
            self.watcher.pause_transcribing(audio, _persons_words(future))

    def on_resume(self) -> None:
        """The person spoke again after a pause: tell the watcher (the snapshots stay, as prefixes)."""
        with self._lock:
            for snapshot in self._snapshots:
                snapshot.spoken_after = True
        if self.watcher is not None:
            self.watcher.speech_resumed()

    def transcribe(self, audio: Audio) -> str:
        """The transcript, reusing pause-time work when the audio matches it."""
        samples = audio.resampled(SPEECH_RATE_HZ).samples
        snapshot = self._best_snapshot(samples)
        self.last_reuse = "none"
        if snapshot is not None and (len(snapshot.samples) == len(samples) or _only_silence_after(snapshot, samples)):
            self.last_reuse = "exact"
            return without_looped_tail(snapshot.future.result())
        if snapshot is not None and self.reuse_prefix:
            self.last_reuse = "prefix"
            rest = Audio(samples[len(snapshot.samples):], SPEECH_RATE_HZ)
            head = without_looped_tail(snapshot.future.result())
            tail = self.stt.transcribe(rest) if rest.duration_ms >= MIN_REST_MS else ""
            return " ".join(part for part in (head, tail) if part)
        return self.stt.transcribe(audio)

    def _best_snapshot(self, samples: np.ndarray) -> _Snapshot | None:
        """The longest usable snapshot that is a prefix of these samples; of those that are these samples (or
        them less their silent tail), the longest already transcribed, rather than wait for a longer one."""
        with self._lock:
            usable = [s for s in self._snapshots if not s.future.cancelled() and _is_prefix(s.samples, samples)]
            self._snapshots = []
        ready = [s for s in usable if s.future.done() and _covers(s, samples)]
        return max(ready or usable, key=lambda s: len(s.samples)) if usable else None

    def close(self) -> None:
        """Stop the worker thread."""
        self._pool.shutdown(wait=False, cancel_futures=True)


def looks_finished(text: str) -> bool:
    """True for a transcript that ends a turn: terminal . ? or !, 2+ words, last word not an open ending."""
    return words_verdict(text) is Verdict.COMPLETE


def _persons_words(raw: concurrent.futures.Future[str]) -> concurrent.futures.Future[str]:
    """A future of the transcript with Whisper's looped tail cut (what transcribe() will return)."""
    words: concurrent.futures.Future[str] = concurrent.futures.Future()

    def done(finished: concurrent.futures.Future[str]) -> None:
        if finished.cancelled():
            words.cancel()
        elif finished.exception() is not None:
            words.set_exception(finished.exception())  # type: ignore[arg-type]
        else:
            words.set_result(without_looped_tail(finished.result()))

    raw.add_done_callback(done)
    return words


def finished_before(snapshots: list[_Snapshot]) -> str | None:
    """The transcript of an earlier snapshot than the newest, in the same pause and ready, that reads as a
    finished turn, when the speech is clear of the room (None if none is): the newest adds silence (or the
    VAD's hangover) to it, so its words are the utterance's. An unfinished-looking one is not taken: the quiet snapshot's "...for happy" is
    the tail's "...for happy?"."""
    newest = snapshots[-1]
    if not newest.clear_of_room():
        return None
    for snapshot in reversed(snapshots[:-1]):
        if _finished_and_covers(snapshot, newest.samples):
            return _text(snapshot)
    return None


def clear_of_room(samples: np.ndarray) -> bool:
    """True when the speech in these samples, which end in TAIL_MS of silence, stands EARLY_WORDS_MIN_SNR_DB
    above that silence (the end-of-turn decision's pause_contour measures the same)."""
    tail = TAIL_MS * SPEECH_RATE_HZ // 1000
    return len(samples) > tail and snr_db(samples[:-tail], samples[-tail:]) >= EARLY_WORDS_MIN_SNR_DB


def _finished_and_covers(snapshot: _Snapshot, samples: np.ndarray) -> bool:
    """The snapshot is transcribed, reads as a finished turn, and these samples add only its silent tail."""
    if not (snapshot.future.done() and _covers(snapshot, samples)):
        return False
    text = _text(snapshot)
    return text is not None and looks_finished(text)


def _covers(snapshot: _Snapshot, samples: np.ndarray) -> bool:
    """These samples are the snapshot's, or the snapshot's and the rest of its silent tail."""
    return len(snapshot.samples) == len(samples) or _only_silence_after(snapshot, samples)


def _text(snapshot: _Snapshot) -> str | None:
    """A snapshot's transcript (waiting for it), or None when it failed or was cancelled."""
    try:
        return snapshot.future.result()
    except Exception:  # noqa: BLE001 - a failed pause transcript just means: no words to judge by
        return None


def _only_silence_after(snapshot: _Snapshot, samples: np.ndarray) -> bool:
    """True when the utterance is the snapshot plus the rest of its silent tail: an early pause snapshot
    (before TAIL_MS of silence) after which nobody spoke. Its transcript is the utterance's."""
    extra = len(samples) - len(snapshot.samples)
    return not snapshot.spoken_after and 0 <= extra <= silent_tail_samples()


def silent_tail_samples() -> int:
    """The most audio an early snapshot may lack of the utterance: the VAD's hangover after a quiet snapshot
    (voiced but quiet frames, HANGOVER_MAX_MS at most) and the endpointer's TAIL_MS of silence."""
    return (HANGOVER_MAX_MS + TAIL_MS) * SPEECH_RATE_HZ // 1000


def _is_prefix(head: np.ndarray, whole: np.ndarray) -> bool:
    """True if head is the beginning of whole."""
    return len(head) <= len(whole) and bool(np.array_equal(head, whole[: len(head)]))
