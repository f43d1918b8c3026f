"""Summaries of per-turn timings: median and 95th percentile per stage."""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable


def p95(values: list[float]) -> float:
    """95th percentile by nearest rank (with few turns this is the slowest one or close to it)."""
    ordered = sorted(values)
    rank = max(1, math.ceil(0.95 * len(ordered)))
    return ordered[rank - 1]


def summarize(turns: Iterable[dict[str, float]]) -> dict[str, dict[str, float]]:
    """{stage: {median, p95, n}} over the turns that have that stage."""
    columns: dict[str, list[float]] = {}
    for timings in turns:
        for key, value in timings.items():
            columns.setdefault(key, []).append(value)
    return {key: {"median": round(statistics.median(vals), 1), "p95": round(p95(vals), 1), "n": len(vals)}
            for key, vals in columns.items()}
