"""The pitch at the end of the speech: the tracker on known tones, espeak-ng's held phrases and finished ones,
and the end-of-turn policy reading it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from botson.ears.end_of_turn import TurnPolicy, pause_contour
from botson.ears.prosody import Contour, Tone, contour, pitch_hz, tone
from botson.ears.testset import trim_silence
from botson.ears.turn import Verdict, words_verdict
from botson.ears.turnset import espeak_ssml, longest_gap_ms

RATE = 16000


def _voiced(f0_hz: np.ndarray) -> np.ndarray:
    """A buzzy vowel-like sound (five harmonics) following the pitch track f0_hz (one value a sample)."""
    phase = 2 * np.pi * np.cumsum(f0_hz) / RATE
    return (0.3 * sum(np.sin(k * phase) / k for k in range(1, 6))).astype(np.float32)


def _speech(end_hz: float, seconds: float = 1.5, start_hz: float = 150.0) -> np.ndarray:
    """1.5 s held at start_hz, then 300 ms gliding to end_hz."""
    glide = int(0.3 * RATE)
    track = np.concatenate([np.full(int(seconds * RATE) - glide, start_hz), np.linspace(start_hz, end_hz, glide)])
    return _voiced(track)


def test_the_tracker_finds_a_known_pitch() -> None:
    f0 = pitch_hz(_voiced(np.full(RATE, 180.0)))
    assert len(f0) > 40 and np.median(np.abs(f0[f0 > 0] - 180.0)) < 3.0 and np.mean(f0 > 0) > 0.9


def test_silence_and_noise_are_unpitched() -> None:
    rng = np.random.default_rng(7)
    assert not pitch_hz(np.zeros(RATE, dtype=np.float32)).any()
    assert np.mean(pitch_hz(rng.normal(0, 0.1, RATE).astype(np.float32)) > 0) < 0.2


@pytest.mark.parametrize(("end_hz", "expected"), [
    (110.0, Tone.FALLEN),  # about 5 semitones down: the final lowering of a statement
    (152.0, Tone.LEVEL),   # held at the median: a phrase left open
    (270.0, Tone.RISEN),   # about 10 semitones up: a yes/no question
])
def test_the_end_of_a_glide_reads_as_its_tone(end_hz: float, expected: Tone) -> None:
    assert tone(contour(_speech(end_hz))) is expected


def test_too_little_pitched_audio_says_nothing() -> None:
    short = contour(_voiced(np.full(int(0.2 * RATE), 150.0)))
    assert short.pitched_ms < 300 and tone(short) is None


def test_pause_contour_ignores_the_silence_before_the_judgement() -> None:
    speech = _speech(110.0)
    with_tail = np.concatenate([speech, np.zeros(int(0.2 * RATE), dtype=np.float32)])
    assert replace(pause_contour(with_tail), snr_db=float("inf")) == contour(speech)


@pytest.mark.parametrize(("voice", "rate", "pitch"), [("en-us", 165, 50), ("en-gb", 150, 40)])
def test_espeak_holds_the_phrase_before_a_break_level_and_lowers_a_finished_one(voice: str, rate: int,
                                                                             pitch: int) -> None:
    """One SSML utterance with a break: its first half ends level; the same sentence's end and a statement fall."""
    speech = trim_silence(espeak_ssml('Could you please <break time="800ms"/> remind me about the meeting?',
                                      voice, rate, pitch))
    gap_start_ms, _ = longest_gap_ms(speech)
    samples = speech.samples.astype(np.float32) / 32768
    assert tone(contour(samples[: int(gap_start_ms * 16)])) is Tone.LEVEL
    assert tone(contour(samples)) is Tone.FALLEN
    statement = trim_silence(espeak_ssml("Tell me a joke.", voice, rate, pitch)).samples.astype(np.float32) / 32768
    assert tone(contour(statement)) is Tone.FALLEN


LEVEL = Contour(end_st=0.2, slope_st_per_s=0.0, pitched_ms=600.0)
FALLEN = Contour(end_st=-3.0, slope_st_per_s=-20.0, pitched_ms=600.0)


@pytest.mark.parametrize(("pitch", "looped", "probability", "needed_ms"), [
    (LEVEL, False, 0.9, 1200),   # 'Could you please?' said level: wait the unsure silence
    (FALLEN, False, 0.1, 200),   # finished words, fallen: end soon whatever the model says
    (None, False, None, 200),    # nothing pitched to read: the words decide
    (LEVEL, True, 0.95, 1200),   # a loop, the model sure, but level: still unsure
    (FALLEN, True, 0.95, 200),
])
def test_a_level_end_vetoes_finished_words(pitch: Contour | None, looped: bool, probability: float | None,
                                          needed_ms: int) -> None:
    policy = TurnPolicy(end_silence_ms=1200)
    assert policy.silence_needed_ms(probability, Verdict.COMPLETE, True, looped, pitch) == needed_ms
    assert TurnPolicy(end_silence_ms=1200, level_vetoes=False).silence_needed_ms(
        0.9, Verdict.COMPLETE, True, False, LEVEL) == 200


def test_the_tone_never_ends_words_that_promise_more() -> None:
    policy = TurnPolicy(end_silence_ms=1200)
    assert policy.silence_needed_ms(0.99, Verdict.INCOMPLETE, True, False, FALLEN) == 2000


@pytest.mark.parametrize(("text", "verdict"), [
    ("Yes.", Verdict.COMPLETE), ("Okay", Verdict.COMPLETE), ("No thanks.", Verdict.COMPLETE),
    ("Yes,", Verdict.INCOMPLETE), ("Giraffe.", None), ("Tomorrow", None),
])
def test_a_short_answer_is_a_finished_turn(text: str, verdict: Verdict | None) -> None:
    assert words_verdict(text) is verdict


def test_the_speech_level_over_the_noise_after_it() -> None:
    rng = np.random.default_rng(3)
    speech = _speech(110.0)
    noise = rng.normal(0, 0.01, int(0.2 * RATE)).astype(np.float32)
    measured = pause_contour(np.concatenate([speech, noise])).snr_db
    expected = 10 * np.log10(np.mean(speech.astype(np.float64) ** 2) / 0.01**2)
    assert abs(measured - expected) < 3.0
    assert pause_contour(np.concatenate([speech, np.zeros_like(noise)])).snr_db > 60


def test_with_a_noise_gate_a_noisy_pitch_is_not_read_and_the_model_vetoes_again() -> None:
    noisy = Contour(end_st=0.2, slope_st_per_s=0.0, pitched_ms=600.0, snr_db=8.0)
    assert tone(noisy) is Tone.LEVEL and tone(noisy, min_snr_db=15.0) is None
    gated = TurnPolicy(end_silence_ms=1200, min_snr_db=15.0)
    assert gated.silence_needed_ms(0.3, Verdict.COMPLETE, True, False, noisy) == 1200  # the model's veto
    assert gated.silence_needed_ms(0.7, Verdict.COMPLETE, True, False, noisy) == 200
    assert gated.silence_needed_ms(0.3, Verdict.COMPLETE, True, False, LEVEL) == 1200  # quiet: the tone
