"""Eager transcription with the real whisper: work done during the end silence is reused."""

from __future__ import annotations

from botson.audio import Audio
from botson.ears.eager import EagerTranscriber
from botson.ears.endpoint import Endpointer, WebrtcVad
from botson.ears.sources import FakeMic
from botson.ears.stt import WhisperSTT


async def _heard(mic: FakeMic, eager: EagerTranscriber, end_silence_ms: int) -> str:
    """Listen for one utterance with the eager transcriber attached; its transcript."""
    endpointer = Endpointer(WebrtcVad(2), end_silence_ms, 150, 15000, 3000, 300)
    eager.attach(endpointer)
    utterance = await endpointer.listen(mic, lambda _e: None)
    assert utterance is not None
    return eager.transcribe(utterance.audio)


async def test_pause_time_transcript_is_reused_at_the_end(whisper: WhisperSTT, speech: Audio) -> None:
    mic = FakeMic()
    mic.silence(300)
    mic.play(speech)
    mic.silence(1500)
    eager = EagerTranscriber(whisper)
    text = await _heard(mic, eager, 600)
    assert eager.last_reuse == "exact"
    assert "robot" in text.lower()
    eager.close()


async def test_speech_after_a_pause_is_transcribed_whole(whisper: WhisperSTT, speech: Audio,
                                                         speech_second: Audio) -> None:
    mic = FakeMic()
    mic.play(speech)
    mic.silence(500)
    mic.play(speech_second)
    mic.silence(1500)
    eager = EagerTranscriber(whisper)
    text = (await _heard(mic, eager, 900)).lower()
    assert eager.last_reuse == "exact", "the last pause snapshot covers the whole utterance"
    assert "robot" in text and "music" in text
    eager.close()


def test_prefix_reuse_joins_both_parts(whisper: WhisperSTT, speech: Audio, speech_second: Audio) -> None:
    eager = EagerTranscriber(whisper, reuse_prefix=True)
    first = Audio.concat([speech, Audio.silence(200)])
    eager.on_pause(first)
    text = eager.transcribe(Audio.concat([first, Audio.silence(300), speech_second])).lower()
    assert eager.last_reuse == "prefix"
    assert "robot" in text and "music" in text
    eager.close()


def test_unrelated_audio_is_transcribed_afresh(whisper: WhisperSTT, speech: Audio, speech_second: Audio) -> None:
    eager = EagerTranscriber(whisper, reuse_prefix=True)
    eager.on_pause(speech)
    text = eager.transcribe(speech_second).lower()
    assert eager.last_reuse == "none"
    assert "music" in text and "robot" not in text
    eager.close()
