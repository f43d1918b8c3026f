"""The early pause snapshot (ears.pause_snapshot_ms): taken before the endpointer's silent tail is complete (a
second one follows at the tail), reused as the utterance while only silence follows it, never once the person
spoke again."""

from __future__ import annotations

from botson.audio import Audio, write_wav
from botson.ears.base import AudioSource
from botson.ears.eager import EagerTranscriber
from botson.ears.endpoint import TAIL_MS, Endpointer, WebrtcVad
from botson.ears.sources import WavSource
from botson.ears.stt import WhisperSTT


class CountingSTT:
    """The real recogniser, counting the audio it was given (ms of each call)."""

    def __init__(self, stt: WhisperSTT) -> None:
        self.stt, self.name = stt, stt.name
        self.heard_ms: list[float] = []

    def transcribe(self, audio: Audio) -> str:
        """Count, then transcribe."""
        self.heard_ms.append(audio.duration_ms)
        return self.stt.transcribe(audio)


async def _listen(source: AudioSource, stt: CountingSTT, snapshot_ms: int) -> tuple[EagerTranscriber, list[Audio], Audio]:
    """One utterance through an endpointer whose pause hook fires at snapshot_ms; (eager, pause snapshots, audio)."""
    endpointer = Endpointer(WebrtcVad(2), 1000, 150, 15000, 3000, 300)
    endpointer.hook_pauses_early(snapshot_ms)
    eager = EagerTranscriber(stt).attach(endpointer)
    snapshots: list[Audio] = []
    hook = endpointer.on_pause
    assert hook is not None

    def seen(audio: Audio) -> None:
        snapshots.append(audio)
        hook(audio)

    endpointer.on_pause = seen
    utterance = await endpointer.listen(source, lambda _e: None)
    assert utterance is not None
    return eager, snapshots, utterance.audio


def _said(tmp_path, *parts: Audio) -> WavSource:  # type: ignore[no-untyped-def]
    """A source that plays these parts one after the other, then ends."""
    return WavSource(write_wav(tmp_path / "said.wav", Audio.concat(list(parts))), realtime=False)


async def test_a_snapshot_followed_by_silence_is_the_utterance(whisper: WhisperSTT, speech: Audio,
                                                               tmp_path) -> None:  # type: ignore[no-untyped-def]
    stt = CountingSTT(whisper)
    eager, snapshots, audio = await _listen(_said(tmp_path, Audio.silence(300), speech, Audio.silence(1500)), stt, 100)
    early, tail = snapshots[-2], snapshots[-1]  # one pause, two snapshots: at 100 ms and at the 200 ms tail
    assert len(tail.samples) - len(early.samples) == (TAIL_MS - 100) * 16
    assert len(audio.samples) == len(tail.samples), "the tail's snapshot is the utterance: its transcript is final"
    text = eager.transcribe(audio)
    assert eager.last_reuse == "exact" and "robot" in text.lower()
    assert len(stt.heard_ms) == len(snapshots), "the end transcribed nothing again"
    eager.close()


async def test_speech_after_an_early_snapshot_is_never_taken_for_silence(
        whisper: WhisperSTT, speech: Audio, speech_second: Audio, tmp_path) -> None:  # type: ignore[no-untyped-def]
    # The person goes on just after the 100 ms snapshot (webrtc hears about 100 ms of a digital silence as
    # speech, so 240 ms of silence is 140 ms of unvoiced frames) and the audio ends 100 ms into the word:
    # the utterance is then less than TAIL_MS longer than the snapshot, but not silence.
    word = Audio(speech_second.samples[16 * 300: 16 * 400], speech_second.sample_rate_hz)
    stt = CountingSTT(whisper)
    eager, snapshots, audio = await _listen(_said(tmp_path, Audio.silence(300), speech, Audio.silence(240), word),
                                            stt, 100)
    assert 0 < len(audio.samples) - len(snapshots[-1].samples) <= TAIL_MS * 16
    eager.transcribe(audio)
    assert eager.last_reuse == "none", "the words after the snapshot were transcribed"
    assert stt.heard_ms[-1] == audio.duration_ms
    eager.close()


def test_the_hook_is_whole_frames_inside_the_tail() -> None:
    endpointer = Endpointer(WebrtcVad(2), 800)
    for asked, fired in ((110, 100), (100, 100), (500, TAIL_MS), (0, 20)):
        endpointer.hook_pauses_early(asked)
        assert endpointer.pause_hook_ms == fired
