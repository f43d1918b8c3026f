"""The study's SQLite file: the Recorder's tables plus survey_answers, committed one answer at a time."""

from __future__ import annotations

import argparse
import json
import sqlite3
import sys
from dataclasses import dataclass, field
from pathlib import Path

from botson.brain.memory_store import MEMORY_SCHEMA, delete_participant_memory
from botson.study.model import Study

DB_NAME = "study.sqlite"
"""File name of a study's database inside its data folder."""

ANSWERS_SCHEMA = """
CREATE TABLE IF NOT EXISTS survey_answers (
    id INTEGER PRIMARY KEY, study TEXT, participant TEXT, item TEXT, value TEXT, at TEXT,
    UNIQUE (study, participant, item));
"""


def database_path(study: Study, data: str | None = None) -> Path:
    """The study's SQLite file: DATA/study.sqlite (DATA from --data or the study file)."""
    folder = Path(data).expanduser() if data else study.data_path()
    return folder / DB_NAME


class AnswerStore:
    """Survey answers in the study's SQLite file; each answer is committed as soon as it is given."""

    def __init__(self, path: Path) -> None:
        from botson.record.sqlite import open_database

        self.path = path
        self.db = open_database(path)
        self.db.executescript(ANSWERS_SCHEMA)

    def save(self, study: str, participant: str, item: str, value: str) -> None:
        """Store (or replace) one answer, committed now."""
        from botson.record.sqlite import utc_now

        self.db.execute("INSERT OR REPLACE INTO survey_answers (study, participant, item, value, at) "
                        "VALUES (?, ?, ?, ?, ?)", (study, participant, item, value, utc_now()))

    def answers(self, study: str, participant: str) -> dict[str, str]:
        """This participant's answers by item id."""
        rows = self.db.execute("SELECT item, value FROM survey_answers WHERE study = ? AND participant = ?",
                               (study, participant)).fetchall()
        return {r["item"]: r["value"] for r in rows}

    def close(self) -> None:
        """Close the file."""
        self.db.close()


@dataclass
class Withdrawal:
    """What a withdrawal deleted."""

    rows: dict[str, int] = field(default_factory=dict)
    """Rows deleted per table."""
    audio_files: int = 0

    @property
    def total_rows(self) -> int:
        """All rows deleted."""
        return sum(self.rows.values())


def withdraw(path: Path, study: str, participant: str) -> Withdrawal:
    """Delete a participant's conversations, turns, events, answers, memory and audio files, in one transaction."""
    result = Withdrawal()
    if not path.is_file():
        return result
    db = sqlite3.connect(str(path), isolation_level=None)
    try:
        db.executescript(ANSWERS_SCHEMA + MEMORY_SCHEMA)
        ids = _conversation_ids(db, study, participant)
        audio = _audio_paths(db, ids)
        db.execute("BEGIN IMMEDIATE")
        marks = ",".join("?" * len(ids))
        for table, column in (("events", "conversation_id"), ("turns", "conversation_id"), ("conversations", "id")):
            result.rows[table] = db.execute(f"DELETE FROM {table} WHERE {column} IN ({marks})", ids).rowcount if ids else 0
        result.rows["survey_answers"] = db.execute(
            "DELETE FROM survey_answers WHERE study = ? AND participant = ?", (study, participant)).rowcount
        result.rows["participant_memory"] = delete_participant_memory(db, study, participant)
        db.execute("COMMIT")
    finally:
        db.close()
    result.audio_files = _delete_files(audio)
    return result


def _conversation_ids(db: sqlite3.Connection, study: str, participant: str) -> list[str]:
    """Conversations tagged with this study and participant."""
    ids = []
    for conversation_id, tags in db.execute("SELECT id, tags FROM conversations").fetchall():
        found = json.loads(tags or "{}")
        if found.get("study") == study and found.get("participant") == participant:
            ids.append(conversation_id)
    return ids


def _audio_paths(db: sqlite3.Connection, ids: list[str]) -> list[Path]:
    """Audio files the turns of these conversations point at."""
    if not ids:
        return []
    marks = ",".join("?" * len(ids))
    rows = db.execute(f"SELECT audio_path FROM turns WHERE conversation_id IN ({marks})", ids).fetchall()
    return [Path(r[0]) for r in rows if r[0]]


def _delete_files(paths: list[Path]) -> int:
    """Delete the files that exist; how many went."""
    deleted = 0
    for path in set(paths):
        if path.is_file():
            path.unlink()
            deleted += 1
    return deleted


def withdraw_cli(args: argparse.Namespace) -> int:
    """`botson study withdraw STUDY --participant P03`."""
    from botson.study.load import load_study

    study = load_study(args.study)
    participant = study.check_participant(args.participant)
    path = database_path(study, args.data)
    result = withdraw(path, study.name, participant)
    if result.total_rows == 0 and result.audio_files == 0:
        print(f"botson: warning: no data for {participant} in {study.name} at {path}: nothing was deleted; "
              "check the participant ID and --data", file=sys.stderr)
        return 1
    detail = ", ".join(f"{table} {n}" for table, n in result.rows.items())
    print(f"withdrew {participant} from {study.name}: deleted {result.total_rows} rows ({detail or 'no data'}) "
          f"and {result.audio_files} audio files from {path}")
    if (path.parent / "report").is_dir():
        print(f"note: {path.parent / 'report'} was made before; run `botson study report` again so it no longer "
              f"holds {participant}'s answers (and delete any CSV exported earlier)")
    return 0
