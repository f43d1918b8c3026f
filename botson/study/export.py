"""CSV for R or SPSS: survey answers wide (one row per participant) and long, a row per conversation, raw tables."""

from __future__ import annotations

import argparse
import csv
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from botson.study.analysis import _minutes
from botson.study.data import Dataset, load_data, write_raw_csv
from botson.study.model import Study


def _write(path: Path, header: list[str], rows: Iterable[list[Any]]) -> Path:
    """One CSV file with a header row."""
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)
    return path


def survey_wide(study: Study, data: Dataset, folder: Path) -> Path:
    """survey_wide.csv: participant, order, first condition, then one column per item."""
    header = ["participant", "order", "first_condition", *[i.id for i in study.items]]
    rows = []
    for p in data.participants():
        order = data.order_of(p, study)
        rows.append([p, ">".join(order), order[0], *[data.answer(p, i.id) or "" for i in study.items]])
    return _write(folder / "survey_wide.csv", header, rows)


def survey_long(study: Study, data: Dataset, folder: Path) -> Path:
    """survey_long.csv: one row per participant and item, with the item's kind and condition."""
    header = ["participant", "order", "first_condition", "item", "kind", "condition", "value"]
    rows = []
    for p in data.participants():
        order = data.order_of(p, study)
        for item in study.items:
            value = data.answer(p, item.id)
            if value not in (None, ""):
                rows.append([p, ">".join(order), order[0], item.id, item.kind, item.condition, value])
    return _write(folder / "survey_long.csv", header, rows)


def conversation_summary(data: Dataset, folder: Path) -> Path:
    """conversation_measures.csv: per conversation, turns, minutes, latency, words and gestures."""
    header = ["participant", "condition", "position", "conversation_id", "turns", "minutes",
              "turns_per_minute", "mean_first_audio_ms", "mean_words_per_reply", "gestures"]
    rows = []
    for c in data.conversations:
        turns = [t for t in data.turns if t["conversation_id"] == c["id"]]
        minutes = _minutes(c, [t["at"] for t in turns])
        latencies = [float(t["timings"]["first_audio"]) for t in turns if "first_audio" in t["timings"]]
        words = [len(str(t["reply"] or "").split()) for t in turns]
        rows.append([c["tags"].get("participant", ""), c["tags"].get("condition", ""), c["tags"].get("position", ""),
                     c["id"], len(turns), round(minutes, 3), round(len(turns) / minutes, 3) if minutes else "",
                     round(sum(latencies) / len(latencies), 1) if latencies else "",
                     round(sum(words) / len(words), 2) if words else "", sum(1 for t in turns if t.get("gesture"))])
    return _write(folder / "conversation_measures.csv", header, rows)


def export_all(study: Study, data: Dataset, folder: Path) -> list[Path]:
    """Every CSV: the analysis tables and the raw tables of this study."""
    folder.mkdir(parents=True, exist_ok=True)
    mine = data.for_study(study.name)
    return [survey_wide(study, mine, folder), survey_long(study, mine, folder),
            conversation_summary(mine, folder), *write_raw_csv(mine, folder)]


def data_folder(study: Study, data: str | None) -> Path:
    """The data folder from --data, else the study file's data_dir."""
    return Path(data).expanduser() if data else study.data_path()


def export_cli(args: argparse.Namespace) -> int:
    """`botson study export STUDY --out DIR`."""
    from botson.study.load import load_study

    study = load_study(args.study)
    paths = export_all(study, load_data(data_folder(study, args.data)), Path(args.out).expanduser())
    for path in paths:
        print(f"wrote {path}")
    return 0
