"""The gesture legibility task: a participant watches gestures and names what each one means.

A task file (TOML) lists the gestures, how often each is shown and a seed;
each participant sees them in a seeded random order, each played with its
own seed on the body (the simulated one on the page, or the robot), and picks
a meaning from the list. Answers go to a CSV, one row per trial; the report
gives the accuracy per gesture and the confusion matrix (shown x answered),
so "the meaning of the robot's gestures was not clear in all cases" becomes
a number a lab can improve.

    name = "legibility-example"
    gestures = ["nod", "shake_head", "shrug", "point"]
    plays_per_gesture = 2
    seed = 1
    [labels]                # optional: what the participant reads (default: each gesture's meaning)
    nod = "yes"
"""

from __future__ import annotations

import csv
import random
import tomllib
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from botson.errors import ConfigError

CSV_FIELDS = ("participant", "trial", "gesture", "seed", "answer")


@dataclass(frozen=True)
class LegibilityTask:
    """What the participant is shown and may answer."""

    name: str
    gestures: tuple[str, ...]
    plays_per_gesture: int = 1
    seed: int = 0
    labels: dict[str, str] = field(default_factory=dict)
    """gesture -> the meaning the participant reads."""

    def trials(self, participant: str) -> list[tuple[str, int]]:
        """(gesture, play seed) in this participant's seeded order."""
        shown = [g for g in self.gestures for _ in range(self.plays_per_gesture)]
        order = random.Random(f"{self.seed}:{participant}")
        order.shuffle(shown)
        return [(gesture, order.randrange(65536)) for gesture in shown]


def meaning(about: str) -> str:
    """A gesture's meaning as the participant reads it: the part of its one-line `about` before the colon."""
    return about.split(":", 1)[0].strip() if ":" in about else about.strip()


def load_task(path: str | Path) -> LegibilityTask:
    """Read and check a task file: every gesture is in the library, labels are unique."""
    from botson.body.library import bundled

    path = Path(path)
    try:
        table: dict[str, Any] = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the legibility task ({exc})") from None
    library = bundled()
    gestures = tuple(table.get("gestures", ()))
    unknown = [g for g in gestures if g not in library]
    if not gestures or unknown:
        raise ConfigError(f"{path}: gestures = {list(unknown or gestures)!r}: allowed values are {', '.join(sorted(library))}")
    labels = {g: str(table.get("labels", {}).get(g, meaning(library[g].about))) for g in gestures}
    if len(set(labels.values())) != len(labels):
        raise ConfigError(f"{path}: two gestures have the same label; give each its own under [labels]")
    plays = int(table.get("plays_per_gesture", 1))
    if plays < 1:
        raise ConfigError(f"{path}: plays_per_gesture = {plays}: allowed values are 1 or more")
    return LegibilityTask(str(table.get("name", path.stem)), gestures, plays, int(table.get("seed", 0)), labels)


async def run_session(task: LegibilityTask, participant: str, body: Any, ask: Callable[[list[str]], str],
                      out: Path) -> int:
    """Show every trial on the body, ask for the meaning, append one CSV row per trial; the number of trials."""
    choices = [task.labels[g] for g in task.gestures]
    by_label = {label: gesture for gesture, label in task.labels.items()}
    for trial, (gesture, seed) in enumerate(task.trials(participant), start=1):
        if await body.play(gesture, seed=seed):
            await body.wait_idle(30.0)
        append_row(out, (participant, trial, gesture, seed, by_label.get(ask(choices), "")))
    return len(task.trials(participant))


def append_row(out: Path, row: tuple[object, ...]) -> None:
    """One answer onto the CSV (with the header when the file is new), written at once."""
    new_file = not out.exists()
    with out.open("a", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        if new_file:
            writer.writerow(CSV_FIELDS)
        writer.writerow(row)


@dataclass(frozen=True)
class LegibilityReport:
    """Accuracy per gesture and the confusion matrix (rows: gesture shown; columns: gesture answered)."""

    gestures: tuple[str, ...]
    confusion: dict[str, dict[str, int]]
    participants: int

    def accuracy(self, gesture: str) -> float:
        """Share of the trials of this gesture answered right."""
        row = self.confusion[gesture]
        total = sum(row.values())
        return row.get(gesture, 0) / total if total else 0.0

    @property
    def overall(self) -> float:
        """Share of every trial answered right."""
        right = sum(self.confusion[g].get(g, 0) for g in self.gestures)
        total = sum(sum(row.values()) for row in self.confusion.values())
        return right / total if total else 0.0

    def as_dict(self) -> dict[str, Any]:
        """For --json."""
        return {"participants": self.participants, "overall_accuracy": round(self.overall, 3),
                "accuracy": {g: round(self.accuracy(g), 3) for g in self.gestures}, "confusion": self.confusion}

    def text(self) -> str:
        """Accuracy per gesture, then the confusion matrix, as a plain table."""
        width = max(len(g) for g in self.gestures) + 2
        lines = [f"{self.participants} participants, overall accuracy {self.overall:.0%}", ""]
        lines += [f"{g:<{width}}{self.accuracy(g):>5.0%}" for g in self.gestures]
        lines += ["", "shown \\ answered".ljust(width) + "".join(f"{g[:8]:>9}" for g in [*self.gestures, "none"])]
        for shown in self.gestures:
            row = self.confusion[shown]
            lines.append(f"{shown:<{width}}" + "".join(f"{row.get(g, 0):>9}" for g in [*self.gestures, ""]))
        return "\n".join(lines)


def report(rows: Iterable[dict[str, str]], task: LegibilityTask) -> LegibilityReport:
    """The report of every answer row (a CSV written by run_session)."""
    confusion: dict[str, dict[str, int]] = {g: {} for g in task.gestures}
    participants: set[str] = set()
    for row in rows:
        shown = row["gesture"]
        if shown in confusion:
            counts = Counter(confusion[shown])
            counts[row["answer"]] += 1
            confusion[shown] = dict(counts)
            participants.add(row["participant"])
    return LegibilityReport(task.gestures, confusion, len(participants))


def read_answers(path: Path) -> list[dict[str, str]]:
    """The answer rows of a CSV written by run_session."""
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            return list(csv.DictReader(handle))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the answers ({exc.strerror})") from None
