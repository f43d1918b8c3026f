"""SQLite log of conversations, turns and events; a turn is committed the moment it ends.

WAL mode and one short transaction per turn: killing the process loses nothing
already said. The file is plain SQLite so researchers can open it in anything.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from botson.errors import ConfigError
from botson.events import (
    ConversationStarted,
    Event,
    EventBus,
    GestureStarted,
    ReplyDone,
    ReplyInterrupted,
    TurnDone,
)

SCHEMA = """
CREATE TABLE IF NOT EXISTS conversations (
    id TEXT PRIMARY KEY, started_at TEXT, ended_at TEXT,
    profile TEXT, model TEXT, body TEXT, tags TEXT);
CREATE TABLE IF NOT EXISTS turns (
    id INTEGER PRIMARY KEY, conversation_id TEXT, turn INTEGER, at TEXT,
    transcript TEXT, reply TEXT, sentiment TEXT, gesture TEXT, repaired TEXT,
    audio_path TEXT, timings TEXT, model TEXT);
CREATE TABLE IF NOT EXISTS events (
    id INTEGER PRIMARY KEY, conversation_id TEXT, turn INTEGER, kind TEXT, at_ms REAL, data TEXT);
CREATE INDEX IF NOT EXISTS turns_by_conversation ON turns(conversation_id, turn);
CREATE INDEX IF NOT EXISTS events_by_conversation ON events(conversation_id, turn);
"""

SKIPPED_EVENT_KINDS = {"pose"}
"""Pose streams are tens per second: too many for the log, and the gesture event says what played."""


def utc_now() -> str:
    """Current UTC time, ISO 8601."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def open_database(path: Path) -> sqlite3.Connection:
    """Open (creating) the log file; a bad path is a one-line ConfigError."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        connection = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None)
        connection.execute("PRAGMA journal_mode=WAL")
        connection.execute("PRAGMA synchronous=NORMAL")
        connection.executescript(SCHEMA)
    except (OSError, sqlite3.Error) as exc:
        raise ConfigError(f"record.path = '{path}': cannot write the log there ({exc}); choose a writable file") from None
    connection.row_factory = sqlite3.Row
    return connection


class Recorder:
    """Listens to the bus and writes each finished turn in one transaction."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.db = open_database(self.path)
        self._lock = threading.Lock()
        self._conversation_id = ""
        self._pending: list[Event] = []

    def attach(self, bus: EventBus) -> None:
        """Record every event from this bus."""
        bus.listen(self.on_event)

    def start_conversation(self, conversation_id: str, profile: str, model: str, body: str,
                           tags: dict[str, str] | None = None) -> None:
        """Write the conversation row now, so even a crash in its first turn leaves a trace."""
        self._conversation_id = conversation_id
        with self._lock:
            self.db.execute(
                "INSERT OR REPLACE INTO conversations VALUES (?, ?, NULL, ?, ?, ?, ?)",
                (conversation_id, utc_now(), profile, model, body, json.dumps(tags or {})),
            )

    def end_conversation(self) -> None:
        """Stamp the conversation's end time."""
        if self._conversation_id:
            with self._lock:
                self.db.execute("UPDATE conversations SET ended_at = ? WHERE id = ?",
                                (utc_now(), self._conversation_id))

    def on_event(self, event: Event) -> None:
        """Buffer events; commit the turn when its TurnDone arrives."""
        if event.kind in SKIPPED_EVENT_KINDS or isinstance(event, ConversationStarted):
            return
        self._pending.append(event)
        if isinstance(event, TurnDone):
            self._commit_turn(event)

    def _commit_turn(self, done: TurnDone) -> None:
        """One transaction: the turn row and all its events."""
        events = [e for e in self._pending if e.turn == done.turn]
        self._pending = [e for e in self._pending if e.turn != done.turn]
        reply = next((e for e in reversed(events) if isinstance(e, ReplyDone)), None)
        gesture = next((e.gesture for e in events if isinstance(e, GestureStarted)), "")
        transcript = next((getattr(e, "text", "") for e in events if e.kind == "transcript"), "")
        cut = next((e for e in events if isinstance(e, ReplyInterrupted)), None)
        said = cut.spoken if cut else reply.text if reply else ""
        row = (self._conversation_id, done.turn, utc_now(), transcript,
               said, reply.sentiment if reply else "", gesture,
               json.dumps(reply.repaired if reply else []), done.audio_path,
               json.dumps(done.timings_ms), reply.model if reply else "")
        with self._lock:
            self.db.execute("BEGIN")
            self.db.execute("INSERT INTO turns (conversation_id, turn, at, transcript, reply, sentiment, gesture,"
                            " repaired, audio_path, timings, model) VALUES (?,?,?,?,?,?,?,?,?,?,?)", row)
            self.db.executemany(
                "INSERT INTO events (conversation_id, turn, kind, at_ms, data) VALUES (?,?,?,?,?)",
                [(self._conversation_id, e.turn, e.kind, e.at_ms, json.dumps(e.to_dict())) for e in events],
            )
            self.db.execute("COMMIT")

    def turns(self, conversation_id: str | None = None) -> list[dict[str, Any]]:
        """Logged turns, oldest first, with JSON columns decoded."""
        query = "SELECT * FROM turns"
        args: tuple[str, ...] = ()
        if conversation_id:
            query, args = query + " WHERE conversation_id = ?", (conversation_id,)
        with self._lock:
            rows = self.db.execute(query + " ORDER BY id", args).fetchall()
        return [_decode(dict(r), ("repaired", "timings")) for r in rows]

    def conversations(self, **tag_filters: str) -> list[dict[str, Any]]:
        """Conversations whose tags match every filter given."""
        with self._lock:
            rows = self.db.execute("SELECT * FROM conversations ORDER BY started_at").fetchall()
        found = [_decode(dict(r), ("tags",)) for r in rows]
        return [c for c in found if all(c["tags"].get(k) == v for k, v in tag_filters.items())]

    def delete_conversations(self, ids: list[str]) -> int:
        """Delete conversations with their turns and events; returns rows deleted."""
        total = 0
        with self._lock:
            self.db.execute("BEGIN")
            for table, column in (("events", "conversation_id"), ("turns", "conversation_id"),
                                  ("conversations", "id")):
                marks = ",".join("?" * len(ids))
                total += self.db.execute(f"DELETE FROM {table} WHERE {column} IN ({marks})", ids).rowcount
            self.db.execute("COMMIT")
        return total

    def close(self) -> None:
        """Close the file."""
        with self._lock:
            self.db.close()


def _decode(row: dict[str, Any], json_columns: tuple[str, ...]) -> dict[str, Any]:
    """Decode the JSON columns of a row."""
    for column in json_columns:
        row[column] = json.loads(row[column]) if row.get(column) else ({} if column != "repaired" else [])
    return row
