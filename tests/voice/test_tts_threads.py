"""voice.threads reaches piper's real onnxruntime session (threads, no spin-wait); a bad value is one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from botson.config import VoiceConfig, load_config
from botson.errors import ConfigError
from botson.profile import load_profile
from botson.voice.tts import PiperTTS, make_tts

SPINNING = "session.intra_op.allow_spinning"


def _options(tts: object) -> object:
    """The options of the InferenceSession piper actually runs."""
    assert isinstance(tts, PiperTTS)
    return tts.session.get_session_options()


@pytest.mark.parametrize("threads", [1, 3])
def test_voice_threads_set_the_session_threads_and_turn_spinning_off(threads: int) -> None:
    tts = make_tts(VoiceConfig(tts="piper", threads=threads), load_profile("botson"))
    options = _options(tts)
    assert options.intra_op_num_threads == threads  # type: ignore[attr-defined]
    assert options.get_session_config_entry(SPINNING) == "0"  # type: ignore[attr-defined]
    assert len(tts.synthesize("Hello there.").samples) > 0


def test_zero_threads_keeps_onnxruntimes_defaults() -> None:
    options = _options(PiperTTS(threads=0))
    assert options.intra_op_num_threads == 0  # type: ignore[attr-defined]
    with pytest.raises(RuntimeError):
        options.get_session_config_entry(SPINNING)  # type: ignore[attr-defined]


def test_the_default_comes_from_the_config() -> None:
    assert _options(PiperTTS()).intra_op_num_threads == VoiceConfig().threads  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (-1, "voice.threads = -1: allowed values are 0 (onnxruntime's default) to 64"),
        (65, "voice.threads = 65: allowed values are 0 (onnxruntime's default) to 64"),
        ("two", "voice.threads = 'two': expected int"),
    ],
)
def test_a_bad_thread_count_is_one_line_naming_the_key(tmp_path: Path, value: object, message: str) -> None:
    path = tmp_path / "botson.toml"
    path.write_text(f"[voice]\nthreads = {value!r}\n".replace("'", '"'), encoding="utf-8")
    with pytest.raises(ConfigError) as caught:
        load_config(path)
    assert str(caught.value) == f"{path}: {message}"
