"""The turn model engine: our log-mel features against pipecat's own code, the bundled ONNX, the verdicts."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from botson.audio import Audio
from botson.ears.melspec import WINDOW_FRAMES, last_window, log_mel, turn_features
from botson.ears.turn import (
    SilenceTurn,
    SmartTurnModel,
    Verdict,
    WordsTurn,
    make_turn_engine,
    smart_turn_path,
    words_verdict,
)
from botson.errors import ConfigError


def _pipecat_features():  # type: ignore[no-untyped-def]
    """pipecat's numpy feature code, loaded from its file alone (importing pipecat pulls its framework)."""
    path = smart_turn_path().parent.parent / "_whisper_features.py"
    spec = importlib.util.spec_from_file_location("pipecat_whisper_features", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.compute_whisper_log_mel_features


@pytest.mark.parametrize("seconds", [1.5, 8.0, 11.0])
def test_features_match_pipecats_on_speech_and_noise(speech: Audio, seconds: float) -> None:
    rng = np.random.default_rng(7)
    noise = rng.normal(scale=0.05, size=int(seconds * 16000)).astype(np.float32)
    audio = np.concatenate([speech.as_float32(), noise])[-int(seconds * 16000):]
    ours = turn_features(audio)
    assert ours.shape == (1, 80, WINDOW_FRAMES)
    np.testing.assert_allclose(ours[0], _pipecat_features()(last_window(audio)), atol=1e-5)


def test_short_audio_is_zero_padded_at_the_front() -> None:
    window = last_window(np.ones(16000, np.float32))
    assert len(window) == 128000 and not window[:112000].any() and window[112000:].all()
    assert log_mel(np.zeros(1600, np.float32)).shape == (80, 10)


def test_model_file_is_found_without_importing_pipecat() -> None:
    code = ("import sys; from botson.ears.turn import smart_turn_path; p = smart_turn_path(); "
            "print(p.name, 'pipecat' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["smart-turn-v3.2-cpu.onnx", "False"]


def test_model_gives_a_repeatable_probability(speech: Audio) -> None:
    model = SmartTurnModel()
    audio = np.concatenate([speech.as_float32(), np.zeros(3200, np.float32)])
    first, second = model.probability(audio), model.probability(audio)
    assert 0.0 <= first <= 1.0 and first == second
    judgement = model.judge(audio, "")
    assert judgement.verdict is (Verdict.COMPLETE if first > 0.5 else Verdict.INCOMPLETE)


@pytest.mark.parametrize(("text", "verdict"), [
    ("I was thinking about", Verdict.INCOMPLETE), ("My favorite animal is the...", Verdict.INCOMPLETE),
    ("So, um", Verdict.INCOMPLETE), ("I went there and", Verdict.INCOMPLETE),
    ("What is your name?", Verdict.COMPLETE), ("What do you know about?", Verdict.INCOMPLETE),
    ("Tell me a joke.", Verdict.COMPLETE), ("Hello", None), ("", None),
])
def test_words_verdict(text: str, verdict: Verdict | None) -> None:
    assert words_verdict(text) is verdict


def test_engines_behind_one_interface() -> None:
    silence, words = make_turn_engine("silence"), make_turn_engine("words")
    assert isinstance(silence, SilenceTurn) and isinstance(words, WordsTurn)
    empty = np.zeros(0, np.float32)
    assert silence.judge(empty, "and").verdict is Verdict.COMPLETE
    assert words.judge(empty, "and so").probability == 0.0 and words.judge(empty, "Hello").probability == 0.5
    with pytest.raises(ConfigError, match="ears.turn_engine = 'prosody': allowed values are silence, words, model"):
        make_turn_engine("prosody")
