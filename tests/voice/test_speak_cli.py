"""`botson speak`: WAV output, voices, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from botson.audio import read_wav
from botson.cli.main import main


def test_speak_espeak_into_a_wav(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "hello.wav"
    text = "Hello, I am Botson. I am a small robot."
    assert main(["speak", text, "--voice", "espeak", "--profile", "paper", "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["voice"] == "espeak" and result["sentences"] == 2
    assert result["first_audio_ms"] is not None
    audio = read_wav(out, rate_hz=None)
    assert audio.duration_ms == pytest.approx(result["audio_ms"], abs=5)
    assert 1500 <= audio.duration_ms <= 6000


def test_speak_piper_into_a_wav(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "piper.wav"
    assert main(["speak", "Good morning! How are you?", "--voice", "piper", "--out", str(out)]) == 0
    assert "piper: 2 sentence(s)" in capsys.readouterr().out
    assert read_wav(out, rate_hz=None).sample_rate_hz == 22050


def test_unknown_voice_is_one_line_naming_the_allowed_ones(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["speak", "hi", "--voice", "klingon", "--out", "/dev/null"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "klingon" in err and "piper, espeak, openai" in err


def test_nothing_speakable(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["speak", "   🤖  ", "--voice", "espeak", "--out", str(tmp_path / "x.wav")]) == 0
    assert "nothing speakable" in capsys.readouterr().out


def test_no_speaker_device_names_the_fix(capsys: pytest.CaptureFixture[str]) -> None:
    from botson.devices import list_input_devices

    if list_input_devices():
        pytest.skip("this machine has audio devices; the no-device path cannot be shown")
    assert main(["speak", "hi", "--voice", "espeak", "--speaker", "default"]) == 2
    assert "--out FILE.wav" in capsys.readouterr().err
