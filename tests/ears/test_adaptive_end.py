"""Adaptive end of turn: a turn whose pause transcript reads as finished ends at the short end silence."""

from __future__ import annotations

import functools

import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.config import EarsConfig, load_config
from botson.ears import make_endpointer
from botson.ears.eager import EagerTranscriber, looks_finished
from botson.ears.endpoint import TAIL_MS, Endpointer, WebrtcVad
from botson.ears.sources import FakeMic
from botson.ears.stt import WhisperSTT
from botson.profile import load_profile

FULL_MS = 800
SHORT_MS = 400


@functools.cache
def _say(text: str) -> Audio:
    """espeak-ng speech at 16 kHz, trimmed to the speech."""
    from botson.ears.testset import trim_silence
    from botson.voice.tts import EspeakTTS

    return trim_silence(EspeakTTS("en-us", 160, 50).synthesize(text).resampled(SPEECH_RATE_HZ))


def _adaptive() -> Endpointer:
    """A webrtc endpointer with an 800 ms end silence and a 400 ms adaptive one."""
    return Endpointer(WebrtcVad(2), FULL_MS, 150, 15000, 3000, 300, short_end_silence_ms=SHORT_MS)


async def _silence_at_end_ms(endpointer: Endpointer, audio: Audio) -> float:
    """Play audio then silence; the silence after the last voiced frame when the turn was declared over."""
    mic = FakeMic()
    mic.silence(300)
    mic.play(audio)
    mic.silence(2000)
    utterance = await endpointer.listen(mic, lambda _e: None)
    assert utterance is not None
    return mic.position_ms - utterance.end_audio_ms


@pytest.mark.parametrize(("text", "finished"), [
    ("Please tell me the time.", True),
    ("Why is the sky blue?", True),
    ("Hello Botson!", True),
    ("Please tell me the time and", False),
    ("I went to the.", False),
    ("I would like, um.", False),
    ("Hello Botson,", False),
    ("I think...", False),
    ("Yes.", True),  # a short answer is a whole turn (the turn set's 'Yes.', 'No.', 'Okay')
    ("Hello", False),
    ("", False),
    ("The best thing about school is.", False),  # the same open endings as the end-of-turn decision
    ("Do you remember me? Do you remember", True),  # Whisper's looped tail is not the person's

])
def test_looks_finished(text: str, finished: bool) -> None:
    assert looks_finished(text) is finished


async def test_turn_finished_check_ends_at_the_short_silence(speech: Audio) -> None:
    endpointer = _adaptive()
    endpointer.turn_finished = lambda: True
    silence_ms = await _silence_at_end_ms(endpointer, speech)
    assert SHORT_MS <= silence_ms < SHORT_MS + 100 and endpointer.ended_early


async def test_unfinished_turn_waits_the_full_silence(speech: Audio) -> None:
    endpointer = _adaptive()
    endpointer.turn_finished = lambda: False
    silence_ms = await _silence_at_end_ms(endpointer, speech)
    assert FULL_MS <= silence_ms < FULL_MS + 100 and not endpointer.ended_early


async def test_whisper_finished_sentence_ends_early_trailing_and_waits(whisper: WhisperSTT) -> None:
    finished, early = EagerTranscriber(whisper, wait_for_text=True), _adaptive()
    finished.attach(early)
    early_ms = await _silence_at_end_ms(early, _say("Please tell me the time."))
    trailing, full = EagerTranscriber(whisper, wait_for_text=True), _adaptive()
    trailing.attach(full)
    full_ms = await _silence_at_end_ms(full, _say("Please tell me the time because"))
    assert early_ms < SHORT_MS + 100, "a finished sentence ends at the short silence"
    assert full_ms >= FULL_MS, "a trailing 'because' waits the full end silence"
    finished.close()
    trailing.close()


async def test_transcript_not_ready_waits_the_full_silence(speech: Audio) -> None:
    endpointer = _adaptive()
    eager = EagerTranscriber(_NeverDone()).attach(endpointer)
    silence_ms = await _silence_at_end_ms(endpointer, speech)
    assert silence_ms >= FULL_MS and not endpointer.ended_early
    eager.close()


def test_pause_snapshot_comes_early_enough_for_the_short_silence() -> None:
    assert _adaptive().pause_hook_ms == TAIL_MS
    assert Endpointer(WebrtcVad(2), FULL_MS).pause_hook_ms == FULL_MS // 2


def test_paper_profile_keeps_its_fixed_end() -> None:
    paper = load_profile("paper")
    endpointer = make_endpointer(EarsConfig(), paper.end_silence_ms, paper.short_end_silence_ms)
    assert endpointer.end_silence_ms == 1000 and endpointer.short_end_silence_ms == 0


def test_adaptive_end_can_be_switched_off() -> None:
    assert make_endpointer(EarsConfig(), FULL_MS, SHORT_MS).short_end_silence_ms == SHORT_MS
    off = EarsConfig(adaptive_end=False)
    assert make_endpointer(off, FULL_MS, SHORT_MS).short_end_silence_ms == 0
    no_eager = EarsConfig(eager_transcribe=False)
    assert make_endpointer(no_eager, FULL_MS, SHORT_MS).short_end_silence_ms == 0
    assert make_endpointer(EarsConfig(short_end_silence_ms=300), FULL_MS).short_end_silence_ms == 300
    assert make_endpointer(EarsConfig(), FULL_MS, FULL_MS).short_end_silence_ms == 0


def test_nonsense_short_end_silence_leaves_the_end_fixed() -> None:
    assert make_endpointer(EarsConfig(short_end_silence_ms=-5), FULL_MS).short_end_silence_ms == 0
    assert make_endpointer(EarsConfig(short_end_silence_ms=50), FULL_MS).short_end_silence_ms == TAIL_MS


def test_config_key_is_known() -> None:
    assert load_config(overrides={"ears.short_end_silence_ms": 400}).ears.short_end_silence_ms == 400


class _NeverDone:
    """A recogniser slower than any end silence."""

    name = "never"

    def transcribe(self, audio: Audio) -> str:
        """Block well past the test."""
        import time

        time.sleep(1.5)
        return "Please tell me the time."
