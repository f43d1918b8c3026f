"""`botson listen --wav FILE --json` on a generated file with known speech boundaries."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from botson.audio import Audio, write_wav
from botson.cli.main import main


@pytest.mark.slow
def test_listen_json_reports_transcript_and_boundaries(tmp_path: Path, speech: Audio, speech_second: Audio,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    path = write_wav(tmp_path / "two.wav", Audio.concat(
        [Audio.silence(1000), speech, Audio.silence(2000), speech_second, Audio.silence(1000)]))
    assert main(["listen", "--wav", str(path), "--json", "--all"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(rows) == 2
    assert abs(rows[0]["speech_start_ms"] - 1000) < 150
    assert abs(rows[0]["speech_end_ms"] - (1000 + speech.duration_ms)) < 300
    assert rows[1]["speech_start_ms"] > rows[0]["speech_end_ms"] + 1500
    assert "robot" in rows[0]["transcript"].lower() and "music" in rows[1]["transcript"].lower()
    assert rows[0]["recognition_ms"] >= 0


def test_listen_silence_says_no_speech(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_wav(tmp_path / "quiet.wav", Audio.silence(1500))
    assert main(["listen", "--wav", str(path), "--json", "--stt", "openai"]) == 1
    assert json.loads(capsys.readouterr().out) == {"transcript": "", "no_speech": True}


def test_listen_not_a_wav_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "x.wav"
    path.write_bytes(b"\x00" * 100)
    assert main(["listen", "--wav", str(path)]) == 2
    err = capsys.readouterr().err
    assert "not a readable PCM WAV" in err and err.count("\n") == 1
