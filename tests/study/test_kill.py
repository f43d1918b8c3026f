"""Data safety with a real kill: SIGKILL a scripted session mid-way; every finished turn is in the file."""

from __future__ import annotations

import asyncio
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

from botson.study.console import Console
from botson.study.load import load_study
from botson.study.script import load_script
from botson.study.session import Session

from .conftest import PAPER_STUDY, ROOT, SCRIPT, fast_study_text

LINES = [f"Clue number {n}: what is a word for the sea?" for n in range(1, 9)]
WAIT_S = 170.0
"""Longest wait for the first two turns on a busy 2-core machine."""


def committed_turns(db: Path) -> list[str]:
    """Transcripts of the turns committed so far (read-only; none while the file is not there)."""
    if not db.is_file():
        return []
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1) as connection:
            return [r[0] for r in connection.execute("SELECT transcript FROM turns ORDER BY id")]
    except sqlite3.OperationalError:
        return []


def test_sigkill_mid_session_loses_no_finished_turn(tmp_path: Path) -> None:
    study = tmp_path / "study.toml"
    study.write_text(fast_study_text(PAPER_STUDY.read_text(), keep_audio=False))
    script = tmp_path / "script.toml"
    quoted = ", ".join(f'"{line}"' for line in LINES)
    script.write_text(f'[conditions.botson]\nlines = [{quoted}]\n[conditions.voice-only]\nlines = ["hi"]\n'
                      + SCRIPT[SCRIPT.index("[survey]"):])
    db, log = tmp_path / "data" / "study.sqlite", tmp_path / "stdout.txt"
    command = [sys.executable, "-m", "botson.cli.main", "study", "run", str(study), "--participant", "P01",
               "--script", str(script), "--data", str(db.parent)]
    with log.open("w") as out:
        process = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT,
                                   env={**os.environ, "PYTHONUNBUFFERED": "1"})
        try:
            deadline = time.monotonic() + WAIT_S
            while len(committed_turns(db)) < 2 and time.monotonic() < deadline and process.poll() is None:
                time.sleep(0.1)
            process.send_signal(signal.SIGKILL)
        finally:
            process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL, log.read_text()
    saved = committed_turns(db)
    assert len(saved) >= 2, log.read_text()
    assert saved == LINES[: len(saved)]  # in order, none lost before the last committed one
    printed = [line.split("you: ", 1)[1] for line in log.read_text().splitlines() if "you: " in line]
    assert printed == saved[: len(printed)]  # every turn the experimenter saw finish is in the file
    with sqlite3.connect(db) as connection:
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert connection.execute("SELECT ended_at FROM conversations").fetchall() == [(None,)]
    assert not (db.parent / "audio").exists()  # keep_audio = false: no reply audio written

    resume_after_kill(study, script, db, saved)


def resume_after_kill(study_path: Path, script: Path, db: Path, saved: list[str]) -> None:
    """--resume finishes the session: the killed condition is kept, the next one and the survey run."""
    study = load_study(study_path)
    lines: list[str] = []
    session = Session(study, "P01", db, script=load_script(script, study), resume=True,
                      console=Console(write=lines.append))
    summary = asyncio.run(session.run())
    assert summary.turns == {"voice-only": 1}
    assert any("botson was already run" in line for line in lines)
    assert committed_turns(db) == [*saved, "hi"]
    with sqlite3.connect(db) as connection:
        assert connection.execute("SELECT COUNT(*) FROM survey_answers").fetchone()[0] == 7
