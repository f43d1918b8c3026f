"""`botson gesture` as a user meets it: list, play on a body by URI, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from botson.cli.main import main


def test_list_shows_the_five_gestures_with_letters_then_the_library(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gesture", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:2] for line in lines[:5]] == [
        ["a", "greeting"], ["b", "happy"], ["c", "sad"], ["d", "serious"], ["e", "dance"]
    ]
    assert [line.split()[0] for line in lines[5:]] == ["-"] * (len(lines) - 5) and len(lines) > 10


def test_play_on_the_sim_body_reports_table_and_measured(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["gesture", "play", "b", "--body", "sim://", "--seed", "5", "--json"]) == 0
    [row] = json.loads(capsys.readouterr().out)
    assert row["gesture"] == "happy" and row["seed"] == 5 and row["body"] == "sim"
    assert row["wall_ms"] >= 0.95 * row["table_ms"]


def test_play_a_gesture_file_from_disk(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "shrug.json"
    path.write_text(json.dumps({"name": "shrug", "moves": [
        {"to": {"left_arm": 120, "right_arm": 60}, "ms": 200}, {"to": "rest", "ms": 200}]}), encoding="utf-8")
    assert main(["gesture", "play", str(path), "--body", "sim://"]) == 0
    assert capsys.readouterr().out.startswith("shrug")


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["gesture", "play", "moonwalk", "--body", "sim://"], "unknown gesture 'moonwalk'"),
        (["gesture", "play", "happy", "--body", "none://"], "voice only"),
        (["gesture", "play", "happy", "--body", "serial:///dev/botson-missing"], "cannot open /dev/botson-missing"),
        (["gesture", "play", "happy", "--body", "usb://x"], "allowed values are sim://"),
    ],
)
def test_errors_are_one_line(argv: list[str], words: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err
    assert "going on voice-only" not in err  # a one-shot command doesn't go on
