"""Process signals, end to end: `botson chat` on the reference model and a fake board, stopped by SIGTERM or SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from body.fake_board import FakeBoard

from botson.bench.reference_server import ReferenceServer

ROOT = Path(__file__).resolve().parents[2]
WAIT_S = 60.0
"""Longest wait for the robot to reach a point in its turn (a busy 2-core machine)."""


@pytest.fixture
def board() -> Iterator[FakeBoard]:
    fake = FakeBoard(time_scale=3.0)  # gestures outlast the reply: the board is still moving at the signal
    yield fake
    fake.close()


def start_chat(tmp_path: Path, model_url: str, body: str) -> subprocess.Popen[str]:
    """`botson chat --json` as a lab would run it, reading lines from a pipe."""
    config = tmp_path / "botson.toml"
    config.write_text(f'[brain]\nmodel = "{model_url}|botson-reference"\nfallback = []\n'
                      f'[voice]\ntts = "espeak"\n[body]\nuri = "{body}"\n'
                      f'[record]\npath = "{tmp_path / "log.sqlite"}"\n')
    command = [sys.executable, "-m", "botson.cli.main", "chat", "--json", "--config", str(config)]
    return subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, env={**os.environ, "PYTHONUNBUFFERED": "1"})


def wait_for(check: Callable[[], bool], process: subprocess.Popen[str]) -> None:
    """Poll until check() holds; fail with the robot's output if it died or took too long."""
    deadline = time.monotonic() + WAIT_S
    while not check():
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            out, err = process.communicate()
            pytest.fail(f"the robot never got there\n{out}\n{err}")
        time.sleep(0.05)


def say(process: subprocess.Popen[str], line: str) -> None:
    assert process.stdin is not None
    process.stdin.write(line + "\n")
    process.stdin.flush()


def rows(db: Path, query: str) -> list[tuple[object, ...]]:
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as connection:
        return connection.execute(query).fetchall()


def test_sigterm_rests_the_servos_closes_the_port_and_keeps_the_turn_as_interrupted(
        tmp_path: Path, board: FakeBoard) -> None:
    with ReferenceServer(ttft_ms=100, tokens_per_s=6) as server:  # a reply takes several seconds
        process = start_chat(tmp_path, server.base_url, f"serial://{board.port}")
        say(process, "Hello, how are you?")
        assert process.stdout is not None
        first = json.loads(process.stdout.readline())
        say(process, "Tell me a joke.")
        wait_for(lambda: sum(line.startswith("PLAY") for line in board.received()) == 2, process)
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=WAIT_S)
    assert process.returncode == 0, err  # cleaned up before the hard deadline (143 otherwise)
    assert "stopping (SIGTERM)" in err and "Traceback" not in err
    assert out == ""  # the second turn was not finished
    received = board.received()
    last_play = max(i for i, line in enumerate(received) if line.startswith("PLAY"))
    assert "REST" in received[last_play:]  # servos sent to rest after the gesture in progress
    db = tmp_path / "log.sqlite"
    assert rows(db, "SELECT turn, reply FROM turns") == [(1, first["reply"])]
    kinds = [kind for (kind,) in rows(db, "SELECT kind FROM events WHERE turn = 2 ORDER BY id")]
    assert kinds[0] == "transcript" and kinds[-1] == "turn_interrupted"
    assert rows(db, "PRAGMA integrity_check") == [("ok",)]
    assert rows(db, "SELECT ended_at IS NOT NULL FROM conversations") == [(1,)]


def test_sigkill_loses_no_finished_turn_and_leaves_the_database_intact(tmp_path: Path) -> None:
    lines = [f"Question number {n}: how are you?" for n in range(1, 7)]
    db = tmp_path / "log.sqlite"
    with ReferenceServer(ttft_ms=50, tokens_per_s=100) as server:
        process = start_chat(tmp_path, server.base_url, "sim://")
        for line in lines:
            say(process, line)
        assert process.stdout is not None
        printed = [json.loads(process.stdout.readline())["transcript"] for _ in range(2)]
        process.send_signal(signal.SIGKILL)
        out, _ = process.communicate(timeout=WAIT_S)
    printed += [json.loads(line)["transcript"] for line in out.splitlines() if line.strip()]
    assert process.returncode == -signal.SIGKILL
    saved = [text for (text,) in rows(db, "SELECT transcript FROM turns ORDER BY id")]
    assert saved == lines[: len(saved)]  # in order
    assert printed == saved[: len(printed)]  # every turn the person saw answered is in the file
    assert rows(db, "PRAGMA integrity_check") == [("ok",)]
