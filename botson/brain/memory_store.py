"""Participant memory across conversations (brain.memory = "participant"), in the SQLite record.

One row per (study, participant): the facts as JSON. Only for long-term
studies; a study's withdrawal deletes the row with the rest of the
participant's data (botson/study/store.py).
"""

from __future__ import annotations

import json
import sqlite3
import threading
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from botson.brain.brain import Brain

MEMORY_SCHEMA = """
CREATE TABLE IF NOT EXISTS participant_memory (
    study TEXT, participant TEXT, facts TEXT, updated_at TEXT, PRIMARY KEY (study, participant));
"""


class ParticipantMemory:
    """Facts per participant in the log's SQLite file, written whenever a reply is used."""

    def __init__(self, path: str | Path) -> None:
        from botson.record.sqlite import open_database

        self.path = Path(path)
        self.db = open_database(self.path)
        self.db.executescript(MEMORY_SCHEMA)
        self._lock = threading.Lock()

    def load(self, study: str, participant: str) -> list[tuple[str, str]]:
        """The participant's facts, oldest first ([] for someone new)."""
        with self._lock:
            row = self.db.execute("SELECT facts FROM participant_memory WHERE study = ? AND participant = ?",
                                  (study, participant)).fetchone()
        if not row:
            return []
        try:
            return [(str(k), str(v)) for k, v in json.loads(row[0])]
        except (ValueError, TypeError):
            return []  # a damaged row is forgotten rather than breaking the conversation

    def save(self, study: str, participant: str, facts: list[tuple[str, str]]) -> None:
        """Replace the participant's facts, committed now."""
        from botson.record.sqlite import utc_now

        with self._lock:
            self.db.execute("INSERT OR REPLACE INTO participant_memory VALUES (?, ?, ?, ?)",
                            (study, participant, json.dumps(facts), utc_now()))

    def close(self) -> None:
        """Close the file."""
        with self._lock:
            self.db.close()


def delete_participant_memory(db: sqlite3.Connection, study: str, participant: str) -> int:
    """Delete a participant's memory (the table must exist: run MEMORY_SCHEMA first); rows deleted."""
    return db.execute("DELETE FROM participant_memory WHERE study = ? AND participant = ?",
                      (study, participant)).rowcount


_STORES: dict[Path, ParticipantMemory] = {}
"""One open store per SQLite file."""


def start_conversation(brain: Brain, record_path: Path | None, tags: dict[str, str] | None) -> None:
    """The brain's new conversation; with brain.memory = "participant" a tagged participant's facts come back
    from the record (and are kept there after each reply). Untagged conversations remember for themselves."""
    tags = tags or {}
    participant, study = tags.get("participant", ""), tags.get("study", "")
    if brain.memory_mode != "participant" or not participant or record_path is None:
        brain.new_conversation()
        return
    store = _STORES.get(record_path) or _STORES.setdefault(record_path, ParticipantMemory(record_path))
    brain.new_conversation(store.load(study, participant), keep=lambda facts: store.save(study, participant, facts))
