"""`botson study report`: the summary printed in the terminal, and a self-contained HTML report."""

from __future__ import annotations

import argparse
import html
import math
from datetime import UTC, datetime
from pathlib import Path

from botson.study.analysis import Analysis, OrderEffect, analyse
from botson.study.data import load_data
from botson.study.export import data_folder, export_all
from botson.study.figures import draw_all
from botson.study.stats import KruskalWallis, SignedRank

EFFECT_NOTE = ("Effect sizes: matched-pairs rank-biserial r = (R+ - R-)/(R+ + R-) for Wilcoxon signed-rank; "
               "r = 2U/(n1 n2) - 1 for Mann-Whitney; epsilon^2 = H/(n-1) for Kruskal-Wallis. Signed-rank p is exact without ties, else the normal "
               "approximation; tests are two-sided.")


def _num(value: float, digits: int = 2) -> str:
    """A number with fixed decimals, or '-' for NaN."""
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def _p(value: float) -> str:
    """A p-value for display."""
    return "-" if math.isnan(value) else f"{value:.3f}"


def _signed(test: SignedRank | None) -> str:
    """A signed-rank test in one phrase."""
    if test is None:
        return "no non-zero differences: no test"
    return f"Wilcoxon W={test.w:g}, n={test.n}, p={_p(test.p)} ({test.method}), rank-biserial r={test.r_rank_biserial:+.2f}"


def _order_line(effect: OrderEffect) -> str:
    """One order-effect test in one line."""
    test = effect.test
    head = f"order effect on {effect.item.id}: {' vs '.join(effect.groups)}, "
    if isinstance(test, KruskalWallis):
        return head + f"Kruskal-Wallis H={test.h:.2f}, p={_p(test.p)}, epsilon^2={test.epsilon_squared:.2f}"
    assert test is not None
    return head + f"Mann-Whitney U={test.u:g}, p={_p(test.p)}, r={test.r_rank_biserial:+.2f}"


def summary_lines(a: Analysis) -> list[str]:
    """What the report prints: per item mean, SD, median; tests; choices; orders; objective measures."""
    orders = ", ".join(f"{' -> '.join(o)}: {n}" for o, n in sorted(a.order_counts().items()))
    lines = [f"{a.study.name}: {len(a.participants)} participants; orders {orders}", "",
             f"{'item':22} {'mean':>5} {'SD':>5} {'median':>6} {'n':>3}  question"]
    for r in a.items.values():
        lines.append(f"{r.item.id:22} {_num(r.stats.mean):>5} {_num(r.stats.sd):>5} {_num(r.stats.median, 1):>6} "
                     f"{r.stats.n:>3}  {r.item.text}")
    lines.append("")
    for pair in a.pairs:
        lines.append(f"pair {pair.pair}: {pair.first.item.condition} {_num(pair.first.stats.mean)} vs "
                     f"{pair.second.item.condition} {_num(pair.second.stats.mean)}; {_signed(pair.test)}")
    for item_id, test in a.neutral.items():
        item = a.study.item(item_id)
        lines.append(f"{item_id} against neutral {(1 + item.points) / 2:g} (1 = {item.low}, {item.points} = "
                     f"{item.high}): {_signed(test)}")
    for item_id, counts in a.choices.items():
        total = sum(counts.values())
        lines.append(f"{item_id}: " + ", ".join(f"{option} {n}/{total}" for option, n in counts.items()))
    lines += [_order_line(effect) for effect in a.order_effects if effect.test]
    lines.append("")
    for m in a.measures:
        lines.append(f"{m.condition}: {m.turns} turns in {m.minutes:.1f} min ({m.turns_per_minute:.2f}/min), "
                     f"voice-to-voice latency mean {_num(m.latency_ms.mean, 0)} ms (median {_num(m.latency_ms.median, 0)}), "
                     f"{_num(m.words_per_reply.mean, 1)} words per reply, {m.gestures} gestures "
                     f"({m.gestures_per_turn:.2f} per turn)")
    return lines


def _table(header: list[str], rows: list[list[str]]) -> str:
    """An HTML table from text cells (escaped)."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _items_table(a: Analysis) -> str:
    """Per item: question, anchors, n, mean, SD, median, range."""
    rows = [[r.item.id, r.item.text, " / ".join(r.item.anchors), str(r.stats.n), _num(r.stats.mean),
             _num(r.stats.sd), _num(r.stats.median, 1), f"{r.stats.low:g}-{r.stats.high:g}" if r.stats.n else "-"]
            for r in a.items.values()]
    return _table(["item", "question", "anchors (1 / top)", "n", "mean", "SD", "median", "range"], rows)


def _measures_table(a: Analysis) -> str:
    """Objective measures per condition."""
    rows = [[m.condition, str(m.conversations), str(m.turns), f"{m.minutes:.1f}", f"{m.turns_per_minute:.2f}",
             _num(m.latency_ms.mean, 0), _num(m.latency_ms.median, 0), _num(m.latency_ms.sd, 0),
             _num(m.words_per_reply.mean, 1), str(m.gestures), f"{m.gestures_per_turn:.2f}"] for m in a.measures]
    return _table(["condition", "conversations", "turns", "minutes", "turns/min", "latency mean ms",
                   "latency median ms", "latency SD ms", "words/reply", "gestures", "gestures/turn"], rows)


def _open_answers(a: Analysis) -> str:
    """Open-ended answers, item by item."""
    parts = []
    for item_id, answers in a.open_answers.items():
        entries = "".join(f"<li><b>{html.escape(p)}</b>: {html.escape(t)}</li>" for p, t in answers)
        parts.append(f"<h3>{html.escape(a.study.item(item_id).text)}</h3><ul>{entries}</ul>")
    return "".join(parts)


STYLE = """body{font-family:system-ui,sans-serif;max-width:60rem;margin:2rem auto;padding:0 1rem;color:#222}
table{border-collapse:collapse;margin:1rem 0;font-size:.9rem}td,th{border:1px solid #ccc;padding:.3rem .5rem;
text-align:left}th{background:#f3f3f3}pre{background:#f7f7f7;padding:1rem;white-space:pre-wrap;font-size:.85rem}
figure{margin:1rem 0}img{max-width:100%}figcaption{font-size:.9rem;color:#555}"""


def _design_table(a: Analysis) -> str:
    """Conditions and how many participants had each order."""
    rows = [[c.name, c.label, c.profile, c.model or "(config)", c.voice or "(profile)", c.body, c.gesture_mode]
            for c in a.study.conditions]
    counts = a.order_counts()
    orders = [[f"order {n}", " -> ".join(o), str(counts.get(o, 0))]
              for n, o in enumerate(a.study.counterbalancing.orders, start=1)]
    return (_table(["condition", "label", "profile", "model", "voice", "body", "gestures"], rows)
            + _table([f"{a.study.counterbalancing.method} order", "conditions", "participants"], orders))


def render_html(a: Analysis, charts: list[tuple[str, Path]], csvs: list[Path]) -> str:
    """The whole report page; figures are PNG files beside it, everything else inline."""
    figures = "".join(f'<figure><img src="{html.escape(p.name)}" alt="{html.escape(c)}">'
                      f"<figcaption>{html.escape(c)}</figcaption></figure>" for c, p in charts)
    links = "".join(f'<li><a href="{html.escape(p.name)}">{html.escape(p.name)}</a></li>' for p in csvs)
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (f"<!doctype html><html lang=en><head><meta charset=utf-8><title>{html.escape(a.study.title)}</title>"
            f"<style>{STYLE}</style></head><body><h1>{html.escape(a.study.title)}</h1>"
            f"<p>Study <code>{html.escape(a.study.name)}</code>, task: {html.escape(a.study.task.description)} "
            f"({a.study.task.time_limit_s:g} s per condition). Generated {stamp}.</p>"
            f"<h2>Design</h2>{_design_table(a)}<h2>Summary</h2><pre>{html.escape(chr(10).join(summary_lines(a)))}</pre>"
            f"<h2>Survey items</h2>{_items_table(a)}<p>{html.escape(EFFECT_NOTE)}</p>"
            f"<h2>Figures</h2>{figures}<h2>Objective measures (turn logs)</h2>{_measures_table(a)}"
            "<p>Voice-to-voice latency is timings_ms.first_audio: from the end of the person's speech to the "
            "first reply audio.</p>"
            f"<h2>Open-ended answers</h2>{_open_answers(a)}<h2>Data for R or SPSS</h2><ul>{links}</ul>"
            "</body></html>")


def write_report(a: Analysis, data_csvs: list[Path], out: Path) -> Path:
    """Draw the figures and write report.html beside them."""
    charts = draw_all(a, out)
    path = out / "report.html"
    path.write_text(render_html(a, charts, data_csvs), encoding="utf-8")
    return path


def report_cli(args: argparse.Namespace) -> int:
    """`botson study report STUDY [--data DIR] [--out DIR]`."""
    from botson.study.load import load_study

    study = load_study(args.study)
    folder = data_folder(study, args.data)
    data = load_data(folder)
    analysis = analyse(study, data)
    out = Path(args.out).expanduser() if args.out else folder / "report"
    csvs = export_all(study, data, out)
    path = write_report(analysis, csvs, out)
    print("\n".join(summary_lines(analysis)))
    print(f"\nreport: {path} ({len(list(out.glob('*.png')))} figures, {len(csvs)} CSV files)")
    return 0
