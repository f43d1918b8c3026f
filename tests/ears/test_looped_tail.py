"""Whisper's looped tail ('Do you remember me? Do you remember') is not the person's words: cut, and never an open thought."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ, Audio, float_to_int16, write_wav
from botson.config import EarsConfig
from botson.ears import make_hearing
from botson.ears.end_of_turn import TurnPolicy
from botson.ears.metrics import words
from botson.ears.sources import WavSource
from botson.ears.transcript import repeats_a_sentence, without_looped_tail
from botson.ears.turn import Verdict, looped, words_verdict
from botson.events import Event

LOOPING = ("Do you remember me?", "Do you remember my name?")
"""Questions that tiny.en, on the short window, transcribes with a looped tail (piper, no noise; the second
is the demo's, seen there as 'Do you remember my name? Do you remember my')."""


@functools.cache
def _piper(text: str, length_scale: float) -> Audio:
    """Piper's bundled voice with its noise off, so the audio is the same every run; trimmed, 16 kHz."""
    from piper import SynthesisConfig

    from botson.ears.testset import trim_silence
    from botson.voice.tts import bundled_piper_voice, load_piper_voice

    voice = load_piper_voice(bundled_piper_voice(), 1, False)
    config = SynthesisConfig(length_scale=length_scale, noise_scale=0.0, noise_w_scale=0.0)
    samples = np.concatenate([c.audio_float_array for c in voice.synthesize(text, syn_config=config)])
    return trim_silence(Audio(float_to_int16(samples), int(voice.config.sample_rate)).resampled(SPEECH_RATE_HZ))


@pytest.mark.parametrize(("text", "person_said"), [
    ("Do you remember my name? Do you remember my", "Do you remember my name?"),
    ("Do you remember me? Do you remember", "Do you remember me?"),
    ("I like cats. What about you? I like cats. What", "I like cats. What about you?"),
    ("Hi. Tell me a joke... Hi. Tell me", "Hi. Tell me a joke..."),
    ("What time is it? What", "What time is it? What"),         # one word: maybe the person going on
    ("Can you help me? Can you help me with my homework", "Can you help me? Can you help me with my homework"),
    ("I was thinking about", "I was thinking about"),
    ("Please dance for me. Please dance for me.", "Please dance for me. Please dance for me."),
    ("", ""),
])
def test_a_broken_off_repeat_is_cut_where_it_starts(text: str, person_said: str) -> None:
    assert without_looped_tail(text) == person_said


def test_a_whole_repeated_sentence_is_still_a_loop() -> None:
    assert repeats_a_sentence("Please dance for me. Please dance for me. Please dance")
    assert not repeats_a_sentence("Yes. Yes. I think so.")  # one-word sentences may repeat
    assert not repeats_a_sentence("What time is it? In Tokyo right now.")


def test_a_looped_tail_is_not_an_unfinished_thought() -> None:
    assert words_verdict("Do you remember my name? Do you remember my") is Verdict.COMPLETE
    assert words_verdict("Do you remember me? Do you remember") is Verdict.COMPLETE
    assert words_verdict("Can you tell me about") is Verdict.INCOMPLETE
    assert looped("Do you remember me? Do you remember") and not looped("Do you remember me?")


@pytest.mark.parametrize(("probability", "needed_ms"), [(0.95, 200), (0.6, 1200), (None, 2000)])
def test_finished_words_after_a_loop_end_quickly_only_when_the_model_is_sure(probability: float | None,
                                                                              needed_ms: int) -> None:
    # The loop comes at pauses inside sentences too ('Yesterday I went to the market. Yesterday I went').
    policy = TurnPolicy(end_silence_ms=1200)
    assert policy.silence_needed_ms(probability, Verdict.COMPLETE, True, looped=True) == needed_ms
    assert policy.silence_needed_ms(0.6, Verdict.COMPLETE, True, looped=False) == 200


def test_whisper_cuts_its_own_loop_on_the_short_window(whisper) -> None:  # type: ignore[no-untyped-def]
    before = whisper.loops_cut
    for length_scale in (1.0, 1.3):
        speech = Audio.concat([_piper(LOOPING[0], length_scale), Audio.silence(200)])
        text = whisper.transcribe(speech)
        assert words(text) == words(LOOPING[0]), text
        assert looped(whisper.transcribe_raw(speech))  # what Whisper wrote keeps it, for the decision
    assert whisper.loops_cut > before  # the loop really happened (on every scale, measured) and was cut


async def test_a_looped_pause_transcript_does_not_hold_the_turn(tmp_path: Path, whisper) -> None:  # type: ignore[no-untyped-def]
    speech = Audio.concat([Audio.silence(400), _piper(LOOPING[1], 1.0), Audio.silence(2500)])
    hearing = make_hearing(EarsConfig(), 800, source=WavSource(write_wav(tmp_path / "q.wav", speech), realtime=False),
                           stt=whisper, short_end_silence_ms=200)
    assert hearing.endpointer.end_of_turn is not None
    hearing.endpointer.end_of_turn.wait = True
    hearing.stt.wait_for_text = True  # type: ignore[attr-defined]
    events: list[Event] = []
    utterance = await hearing.endpointer.listen(hearing.source, events.append)
    assert utterance is not None
    held_ms = utterance.end_detected_audio_ms - utterance.end_audio_ms
    assert held_ms < hearing.endpointer.end_of_turn.policy.end_silence_ms, held_ms  # 'remember' would wait it out
    assert hearing.endpointer.ended_early
    assert looped(hearing.stt.pause_text() or "")  # judged with its loop: the model was sure enough (> 0.9)
    assert words(hearing.stt.transcribe(utterance.audio)) == words(LOOPING[1])
