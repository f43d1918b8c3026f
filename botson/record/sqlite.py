"""SQLite log of conversations, turns and events; a turn is committed the moment it ends.

WAL mode and one short transaction per turn: killing the process loses nothing
already said. The file is plain SQLite so researchers can open it in anything.

The log never stops the conversation: a write that fails (disk full, the file
made read-only, an analysis holding a write lock) waits at most BUSY_TIMEOUT_S,
stays in memory and is written with the next turn once the file takes it again;
the failure is said once on stderr and as a StageError on the bus. A turn still
in progress when the recorder closes (SIGTERM) is kept as its events plus a
'turn_interrupted' event, never as a finished turn.
"""

from __future__ import annotations

import json
import sqlite3
import sys
import threading
import time
from collections.abc import Callable
from datetime import UTC, datetime, timedelta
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
    StageError,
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

BUSY_TIMEOUT_S = 0.2
"""Longest wait for a lock held by another program before a write is kept for later, seconds."""
CLOSE_TIMEOUT_S = 1.0
"""Longest wait for the lock when closing (the last chance to write what is kept), seconds."""
INTERRUPTED_KIND = "turn_interrupted"
SKIPPED_EVENT_KINDS = {"pose"}
"""Pose streams are tens per second: too many for the log, and the gesture event says what played."""


def utc_now() -> str:
    """Current UTC time, ISO 8601."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def wall_now() -> datetime:
    """The machine's wall clock, UTC."""
    return datetime.now(UTC)


class RecordClock:
    """The record's time stamps: the wall clock read when a conversation starts, plus monotonic time since.

    A jump of the wall clock during a conversation (NTP setting a Pi that has no
    real-time clock, a person changing the time) then changes no duration and no
    order inside it; the next conversation starts from the corrected clock."""

    def __init__(self, wall: Callable[[], datetime] = wall_now) -> None:
        self._wall = wall
        self.anchor()

    def anchor(self) -> None:
        """Read the wall clock now (a conversation starts)."""
        self._wall_at, self._monotonic_at = self._wall(), time.monotonic()

    def now(self) -> str:
        """ISO 8601 UTC: the anchor plus the monotonic time elapsed since it."""
        return (self._wall_at + timedelta(seconds=time.monotonic() - self._monotonic_at)).isoformat(
            timespec="milliseconds")


def open_database(path: Path) -> sqlite3.Connection:
    """Open (creating) the log file; a bad path is a one-line ConfigError."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        connection = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None,
                                     timeout=BUSY_TIMEOUT_S)
        connection.execute("PRAGMA journal_mode=WAL")
        connection.execute("PRAGMA synchronous=NORMAL")
        connection.executescript(SCHEMA)
    except (OSError, sqlite3.Error) as exc:
        raise ConfigError(f"record.path = '{path}': cannot write the log there ({exc}); choose a writable file") from None
    connection.row_factory = sqlite3.Row
    return connection


Write = tuple[str, list[tuple[Any, ...]]]
"""One SQL statement and the rows it runs for."""


class Recorder:
    """Listens to the bus and writes each finished turn in one transaction (kept for later if it fails)."""

    def __init__(self, path: str | Path, wall_clock: Callable[[], datetime] = wall_now) -> None:
        self.path = Path(path)
        self.clock = RecordClock(wall_clock)
        self.db = open_database(self.path)
        self._lock = threading.Lock()
        self._conversation_id = ""
        self._pending: list[Event] = []
        self._unwritten: list[list[Write]] = []
        """Transactions the file refused, oldest first, retried with the next one."""
        self._failure = ""
        """The last write failure, '' once the file takes writes again."""
        self._emit: Callable[[Event], object] | None = None
        self._closed = False

    @property
    def unwritten(self) -> int:
        """Transactions kept in memory because the file refused them."""
        return len(self._unwritten)

    def attach(self, bus: EventBus) -> None:
        """Record every event from this bus (and report write failures on it)."""
        bus.listen(self.on_event)
        self._emit = bus.emit

    def start_conversation(self, conversation_id: str, profile: str, model: str, body: str,
                           tags: dict[str, str] | None = None) -> None:
        """Write the conversation row now, so even a crash in its first turn leaves a trace."""
        self._conversation_id = conversation_id
        self.clock.anchor()
        self._write([("INSERT OR REPLACE INTO conversations VALUES (?, ?, NULL, ?, ?, ?, ?)",
                      [(conversation_id, self.clock.now(), profile, model, body, json.dumps(tags or {}))])])

    def end_conversation(self) -> None:
        """Stamp the conversation's end time."""
        if self._conversation_id:
            self._write([("UPDATE conversations SET ended_at = ? WHERE id = ?",
                          [(self.clock.now(), self._conversation_id)])])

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
        row = (self._conversation_id, done.turn, self.clock.now(), transcript,
               said, reply.sentiment if reply else "", gesture,
               json.dumps(reply.repaired if reply else []), done.audio_path,
               json.dumps(done.timings_ms), reply.model if reply else "")
        self._write([("INSERT INTO turns (conversation_id, turn, at, transcript, reply, sentiment, gesture,"
                      " repaired, audio_path, timings, model) VALUES (?,?,?,?,?,?,?,?,?,?,?)", [row]),
                     self._events_write(events)])

    def _events_write(self, events: list[Event]) -> Write:
        """The insert of a turn's events."""
        return ("INSERT INTO events (conversation_id, turn, kind, at_ms, data) VALUES (?,?,?,?,?)",
                [(self._conversation_id, e.turn, e.kind, e.at_ms, json.dumps(e.to_dict())) for e in events])

    def _write(self, transaction: list[Write]) -> bool:
        """Write this transaction after any kept ones; on failure keep them all and say so once."""
        if self._closed:
            return False
        self._unwritten.append(transaction)
        with self._lock:
            try:
                self._write_kept()
            except sqlite3.Error as exc:
                self._refused(str(exc))
                return False
        if self._failure:
            print(f"botson: record: {self.path} takes writes again; nothing was lost", file=sys.stderr)
            self._failure = ""
        return True

    def _write_kept(self) -> None:
        """Every kept transaction, oldest first, each one atomic (the lock held)."""
        while self._unwritten:
            self.db.execute("BEGIN IMMEDIATE")
            try:
                for sql, rows in self._unwritten[0]:
                    self.db.executemany(sql, rows)
                self.db.execute("COMMIT")
            except sqlite3.Error:
                if self.db.in_transaction:
                    self.db.execute("ROLLBACK")
                raise
            self._unwritten.pop(0)

    def _refused(self, reason: str) -> None:
        """Say once (stderr and the bus) that the log refused a write and what is kept."""
        if reason == self._failure:
            return
        self._failure = reason
        message = (f"cannot write {self.path} ({reason}); {self.unwritten} writes kept in memory and "
                   "retried with the next turn")
        print(f"botson: record: {message}", file=sys.stderr)
        if self._emit:
            self._emit(StageError(stage="record", message=message))

    def _keep_interrupted(self) -> None:
        """A turn without its TurnDone: its events and a turn_interrupted event, as a transaction kept."""
        turns = sorted({e.turn for e in self._pending if e.turn})
        if not turns:
            return
        events = [e for e in self._pending if e.turn in turns]
        marks = [(self._conversation_id, t, INTERRUPTED_KIND, events[-1].at_ms,
                  json.dumps({"kind": INTERRUPTED_KIND, "turn": t, "reason": "the robot stopped mid-turn"}))
                 for t in turns]
        write = self._events_write(events)
        self._unwritten.append([(write[0], write[1] + marks)])
        self._pending = []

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
            rows = self.db.execute("SELECT * FROM conversations ORDER BY rowid").fetchall()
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
        """Keep an unfinished turn as interrupted, write what is kept (waiting a little longer), close."""
        if self._closed:
            return
        self._closed = True
        self._keep_interrupted()
        with self._lock:
            self.db.execute(f"PRAGMA busy_timeout = {int(CLOSE_TIMEOUT_S * 1000)}")
            try:
                self._write_kept()
            except sqlite3.Error as exc:
                rescue = self._rescue()
                print(f"botson: record: {self.unwritten} writes could not be saved to {self.path} ({exc}); "
                      + (f"they are in {rescue}" if rescue else "they are lost"), file=sys.stderr)
            self.db.close()

    def _rescue(self) -> Path | None:
        """Write what the database refused as JSON lines beside it (or in the temp folder); where, or None."""
        import tempfile

        lines = "".join(json.dumps({"sql": sql, "rows": rows}, default=str) + "\n"
                        for transaction in self._unwritten for sql, rows in transaction)
        name = f"{self.path.name}.unsaved-{utc_now().replace(':', '')}.jsonl"
        for folder in (self.path.parent, Path(tempfile.gettempdir())):
            try:
                (folder / name).write_text(lines)
                return folder / name
            except OSError:
                continue
        return None


def _decode(row: dict[str, Any], json_columns: tuple[str, ...]) -> dict[str, Any]:
    """Decode the JSON columns of a row."""
    for column in json_columns:
        row[column] = json.loads(row[column]) if row.get(column) else ({} if column != "repaired" else [])
    return row
