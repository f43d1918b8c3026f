"""A study's data in memory: conversations, turns and survey answers, read from SQLite or from CSV."""

from __future__ import annotations

import csv
import json
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from botson.study.model import Study, StudyError
from botson.study.store import DB_NAME

CONVERSATION_COLUMNS = ("id", "started_at", "ended_at", "profile", "model", "body", "tags")
TURN_COLUMNS = ("conversation_id", "turn", "at", "transcript", "reply", "sentiment", "gesture",
                "repaired", "audio_path", "timings", "model")
ANSWER_COLUMNS = ("study", "participant", "item", "value", "at")
JSON_COLUMNS = {"tags": dict, "timings": dict, "repaired": list}
RAW_FILES = {"conversations": CONVERSATION_COLUMNS, "turns": TURN_COLUMNS, "survey_answers": ANSWER_COLUMNS}
"""The raw tables, as CSV files of the same names: what export writes and report reads back."""


@dataclass
class Dataset:
    """The rows of one study: conversations (tags decoded), turns (timings decoded) and answers."""

    conversations: list[dict[str, Any]] = field(default_factory=list)
    turns: list[dict[str, Any]] = field(default_factory=list)
    answers: list[dict[str, Any]] = field(default_factory=list)

    def for_study(self, name: str) -> Dataset:
        """Only this study's rows."""
        conversations = [c for c in self.conversations if c["tags"].get("study") == name]
        ids = {c["id"] for c in conversations}
        return Dataset(conversations, [t for t in self.turns if t["conversation_id"] in ids],
                       [a for a in self.answers if a["study"] == name])

    def participants(self) -> list[str]:
        """Participant IDs seen in answers or conversations, in natural order."""
        seen = {a["participant"] for a in self.answers} | {c["tags"].get("participant", "") for c in self.conversations}
        return sorted((p for p in seen if p), key=_natural)

    def conversation_of(self, participant: str, condition: str) -> dict[str, Any] | None:
        """The (last) conversation of this participant in this condition."""
        found = [c for c in self.conversations
                 if c["tags"].get("participant") == participant and c["tags"].get("condition") == condition]
        return found[-1] if found else None

    def order_of(self, participant: str, study: Study) -> tuple[str, ...]:
        """The order the participant met the conditions: from the logs, else from counterbalancing."""
        mine = [c for c in self.conversations if c["tags"].get("participant") == participant]
        mine.sort(key=lambda c: (int(c["tags"].get("position", 0) or 0), c["started_at"] or ""))
        logged = tuple(dict.fromkeys(c["tags"].get("condition", "") for c in mine))
        return logged if logged else study.order_for(participant)

    def answer(self, participant: str, item: str) -> str | None:
        """One answer ('' or None when not given)."""
        for a in self.answers:
            if a["participant"] == participant and a["item"] == item:
                return str(a["value"])
        return None


def _natural(text: str) -> tuple[str, int]:
    """Sort key so P2 comes before P10."""
    digits = "".join(ch for ch in text if ch.isdigit())
    return (text.rstrip("0123456789"), int(digits) if digits else 0)


def _decode(row: dict[str, Any]) -> dict[str, Any]:
    """JSON columns decoded, integers restored."""
    for column, kind in JSON_COLUMNS.items():
        if column in row:
            row[column] = json.loads(row[column]) if row[column] else kind()
    if "turn" in row and row["turn"] not in (None, ""):
        row["turn"] = int(row["turn"])
    return row


def load_sqlite(path: Path) -> Dataset:
    """Read a study database (read-only; a survey table not made yet reads as empty)."""
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    db.row_factory = sqlite3.Row
    try:
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        rows = {name: [_decode(dict(r)) for r in db.execute(f"SELECT {', '.join(cols)} FROM {name} ORDER BY rowid")]
                if name in tables else [] for name, cols in RAW_FILES.items()}
    finally:
        db.close()
    return Dataset(rows["conversations"], rows["turns"], rows["survey_answers"])


def load_csv_dir(folder: Path) -> Dataset:
    """Read the raw tables back from an export's (or the fixture's) CSV files."""
    rows: dict[str, list[dict[str, Any]]] = {}
    for name in RAW_FILES:
        path = folder / f"{name}.csv"
        if not path.is_file():
            rows[name] = []
            continue
        with path.open(newline="", encoding="utf-8") as handle:
            rows[name] = [_decode(dict(r)) for r in csv.DictReader(handle)]
    return Dataset(rows["conversations"], rows["turns"], rows["survey_answers"])


def load_data(folder: Path) -> Dataset:
    """A data folder's rows: its study.sqlite if there is one, else its raw CSV files."""
    if (folder / DB_NAME).is_file():
        return load_sqlite(folder / DB_NAME)
    if (folder / "survey_answers.csv").is_file():
        return load_csv_dir(folder)
    raise StudyError(f"no study data in {folder}: expected {DB_NAME} or survey_answers.csv "
                     "(run `botson study run` first, or pass --data)")


def write_raw_csv(data: Dataset, folder: Path) -> list[Path]:
    """Write the raw tables as CSV (JSON columns as JSON text) so they read back exactly."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, columns in RAW_FILES.items():
        path = folder / f"{name}.csv"
        with path.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle, lineterminator="\n")
            writer.writerow(columns)
            for row in getattr(data, "answers" if name == "survey_answers" else name):
                writer.writerow([_encode(row.get(c), c) for c in columns])
        written.append(path)
    return written


def _encode(value: Any, column: str) -> Any:
    """A cell: JSON columns as compact JSON, None as empty."""
    if column in JSON_COLUMNS:
        return json.dumps(value if value is not None else JSON_COLUMNS[column](), sort_keys=True)
    return "" if value is None else value
