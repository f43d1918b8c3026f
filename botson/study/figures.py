"""Bar charts like the paper's figures 4-7, and one of the objective measures, as PNG files (Agg)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from botson.study.analysis import Analysis, ItemResult


def _pyplot() -> Any:
    """matplotlib's pyplot on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_groups(analysis: Analysis) -> dict[str, list[ItemResult]]:
    """Scaled items by figure caption, in file order (items sharing a caption share a chart)."""
    groups: dict[str, list[ItemResult]] = {}
    for result in analysis.items.values():
        if result.item.figure:
            groups.setdefault(result.item.figure, []).append(result)
    return groups


def _file_name(caption: str) -> str:
    """A PNG name from a caption: 'Fig. 4: Helpfulness' -> fig-4-helpfulness.png."""
    slug = re.sub(r"[^a-z0-9]+", "-", caption.lower()).strip("-")[:48].rstrip("-")
    return f"{slug or 'figure'}.png"


def draw_item_chart(caption: str, results: list[ItemResult], folder: Path) -> Path:
    """Answer counts per scale point, one bar series per item, the mean in the legend."""
    plt = _pyplot()
    points = results[0].item.points
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=110)
    width = 0.8 / len(results)
    for k, r in enumerate(results):
        counts = [sum(1 for v in r.values.values() if v == p) for p in range(1, points + 1)]
        xs = [p + (k - (len(results) - 1) / 2) * width for p in range(1, points + 1)]
        label = f"{_legend(r)} (mean {r.stats.mean:.2f})"
        ax.bar(xs, counts, width=width * 0.95, label=label)
    ax.set_xticks(range(1, points + 1), _tick_labels(results[0]), fontsize=8)
    ax.set_ylabel("participants")
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_title(caption, fontsize=10)
    tallest = max((sum(1 for v in r.values.values() if v == p) for r in results for p in range(1, points + 1)),
                  default=0)
    ax.set_ylim(0, max(tallest, 1) * 1.3)  # headroom: the legend sits above the bars, never over them
    ax.legend(fontsize=8, loc="upper left", ncols=len(results))
    fig.tight_layout()
    path = folder / _file_name(caption)
    fig.savefig(path)
    plt.close(fig)
    return path


def _legend(result: ItemResult) -> str:
    """A series' name: the condition it rates, else the item id."""
    return result.item.condition or result.item.id


def _tick_labels(result: ItemResult) -> list[str]:
    """1..N under the bars, with the anchors under the ends."""
    item = result.item
    if len(item.anchors) == item.points:
        return [f"{p}\n{a}" for p, a in zip(range(1, item.points + 1), item.anchors, strict=True)]
    labels = [str(p) for p in range(1, item.points + 1)]
    labels[0] += f"\n{item.anchors[0]}"
    labels[-1] += f"\n{item.anchors[-1]}"
    return labels


def draw_measures_chart(analysis: Analysis, folder: Path) -> Path:
    """Voice-to-voice latency (mean and SD) and turns per minute, per condition."""
    plt = _pyplot()
    names = [m.condition for m in analysis.measures]
    fig, (left, right) = plt.subplots(1, 2, figsize=(7.0, 3.2), dpi=110)
    left.bar(names, [m.latency_ms.mean / 1000 for m in analysis.measures],
             yerr=[m.latency_ms.sd / 1000 for m in analysis.measures], capsize=4, color="#4c72b0")
    left.set_ylabel("seconds")
    left.set_title("Voice-to-voice latency (first audio)", fontsize=9)
    right.bar(names, [m.turns_per_minute for m in analysis.measures], color="#dd8452")
    right.set_title("Turns per minute", fontsize=9)
    fig.tight_layout()
    path = folder / "objective-measures.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def draw_all(analysis: Analysis, folder: Path) -> list[tuple[str, Path]]:
    """Every chart of the report: (caption, PNG path)."""
    folder.mkdir(parents=True, exist_ok=True)
    charts = [(caption, draw_item_chart(caption, results, folder))
              for caption, results in figure_groups(analysis).items()]
    if any(m.turns for m in analysis.measures):
        charts.append(("Objective measures per condition", draw_measures_chart(analysis, folder)))
    return charts
