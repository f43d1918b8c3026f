"""`botson eval ears --turns`: the report of the turn-set replay (evaluate_turns): each policy's splits and delays,
the confusion tables, the best sweep rows and the end-mark cue, as JSON or text."""

from __future__ import annotations

import itertools
from typing import Any

from botson.ears.end_of_turn import TurnPolicy
from botson.ears.evaluate_end_mark import end_mark_report
from botson.ears.evaluate_turns import (
    BEFORE_POLICY,
    DEFAULT_POLICY,
    PARTS,
    POLICIES,
    Observed,
    end_ms,
    in_part,
    median_p95,
    model_only,
    observe_set,
    replay,
    score,
    sweep,
)
from botson.ears.turnset import HELD_PREFIX, held_out


def confusion(observed: list[Observed], threshold: float = 0.5) -> dict[str, dict[str, int]]:
    """The model alone at 200 ms of silence: the turn's truth (end / mid-sentence pause) against its verdict."""
    table = {"end": {"complete": 0, "incomplete": 0}, "mid-sentence": {"complete": 0, "incomplete": 0}}
    for o in observed:
        for pause in o.pauses:
            row = table["end" if pause.final else "mid-sentence"]
            row["complete" if pause.probability > threshold else "incomplete"] += 1
    return table


def tone_confusion(observed: list[Observed], policy: TurnPolicy) -> dict[str, dict[str, int]]:
    """The pitch at the end of the speech, every pause: truth (end / mid-sentence) against the tone read."""
    table: dict[str, dict[str, int]] = {truth: {"fallen": 0, "level": 0, "risen": 0, "unknown": 0}
                                        for truth in ("end", "mid-sentence")}
    for o in observed:
        for pause in o.pauses:
            read = policy.tone(pause.pitch)
            table["end" if pause.final else "mid-sentence"][read.value if read else "unknown"] += 1
    return table


def decision_confusion(observed: list[Observed], policy: TurnPolicy) -> dict[str, dict[str, int]]:
    """The whole decision, every pause (instant engines): truth against the silence it asked for."""
    names = {policy.min_silence_ms: "end soon", policy.end_silence_ms: "unsure", policy.max_silence_ms: "hold"}
    table: dict[str, dict[str, int]] = {truth: dict.fromkeys(names.values(), 0) for truth in ("end", "mid-sentence")}
    for o in observed:
        for pause in o.pauses:
            needed = int(end_ms(policy, pause, real=False))
            table["end" if pause.final else "mid-sentence"][names.get(needed, "unsure")] += 1
    return table


def item_group(item_id: str) -> str:
    """The kind of item: 'pause', 'comma-pause', 'done', 'short' or 'ask' (v3's questions), held out or not."""
    stem = item_id.removeprefix(HELD_PREFIX)
    return "comma-pause" if stem.startswith("comma-") else stem.split("-")[0]


def by_group(observed: list[Observed], policy: TurnPolicy) -> dict[str, dict[str, int]]:
    """Per part and kind of item (instant engines): splits or cuts, and finished turns that waited the unsure
    silence or longer."""
    table: dict[str, dict[str, int]] = {}
    for o in observed:
        row = table.setdefault(("held " if held_out(o.item.id) else "tune ") + item_group(o.item.id),
                               {"items": 0, "split": 0, "waited": 0})
        outcome = replay(policy, o, real=False)
        row["items"] += 1
        row["split"] += outcome.split
        row["waited"] += not o.paused and (outcome.delay_ms or 0) >= policy.end_silence_ms
    return dict(sorted(table.items()))


def report(observed: list[Observed]) -> dict[str, Any]:
    """Each policy per part and condition (real and ideal timing), the confusion tables, the best sweep rows,
    the end-mark cue's thresholds."""
    conditions = sorted({o.condition for o in observed}) + ["all"]
    rows = []
    for name, policy in POLICIES.items():
        for part, condition in itertools.product(PARTS, conditions):
            subset = [o for o in in_part(observed, part) if condition in ("all", o.condition)]
            subset = model_only(subset) if name in ("model", "silence 800 ms") else subset
            if subset:
                rows.append({"policy": name, "part": part, "condition": condition, "real": score(policy, subset),
                             "ideal": score(policy, subset, real=False)})
    default = POLICIES[DEFAULT_POLICY]
    best = [{"policy": p.__dict__, **s} for p, s in sweep(observed, default)[:5]]
    timings = [[getattr(p, key) for o in observed for p in o.pauses] for key in ("model_ms", "stt_ms", "prosody_ms")]
    return {"rows": rows, "confusion_model_at_200ms": confusion(observed),
            "confusion_tone": {part: tone_confusion(in_part(observed, part), default) for part in PARTS},
            "confusion_decision": {part: decision_confusion(in_part(observed, part), default) for part in PARTS},
            "confusion_decision_s5": {part: decision_confusion(in_part(observed, part), POLICIES[BEFORE_POLICY])
                                      for part in PARTS},
            "by_group": {name: by_group(observed, POLICIES[name]) for name in (BEFORE_POLICY, DEFAULT_POLICY)},
            "sweep_best": best, "model_ms": median_p95(timings[0]), "stt_ms": median_p95(timings[1]),
            "prosody_cpu_ms": median_p95(timings[2]), "end_mark": end_mark_report(observed, default)}


def run_turns(args: Any) -> int:
    """`botson eval ears --turns`: observe the set, replay the policies, print the report."""
    import asyncio
    import json

    result = report(asyncio.run(observe_set(args)))
    print(json.dumps(result, indent=1) if args.json else _table(result))
    return 0


def _table(result: dict[str, Any]) -> str:
    """The report as text."""
    lines = ["end of turn on the turn set (delay: silence after the last word, ms, median / p95)",
             f"{'policy':<24} {'part':<5} {'condition':<9} {'split/paused':>12} {'cut/finished':>12} "
             f"{'delay real':>14} {'delay ideal':>14} {'splits ideal':>12} {'left after take-back':>20}"]
    for r in result["rows"]:
        real, ideal = r["real"], r["ideal"]
        lines.append(f"{r['policy']:<24} {r['part']:<5} {r['condition']:<9} {real['split_paused']:>5}/{real['paused']:<6} "
                     f"{real['cut_finished']:>5}/{real['finished']:<6} {_fmt(real['finished_delay_ms']):>14} "
                     f"{_fmt(ideal['finished_delay_ms']):>14} {ideal['split_paused']:>12} {real['split_after_take_back']:>20}")
    c = result["confusion_model_at_200ms"]
    lines.append("model alone at 200 ms of silence (p > 0.5 = complete):  complete  incomplete")
    lines += [f"  {truth:<12} {c[truth]['complete']:>40} {c[truth]['incomplete']:>11}" for truth in c]
    for title, key in (("pitch at the end of the speech", "confusion_tone"),
                       (f"decision of '{DEFAULT_POLICY}' at each pause", "confusion_decision")):
        for part, table in result[key].items():
            columns = list(next(iter(table.values())))
            lines.append(f"{title}, {part}: " + "  ".join(f"{c:>8}" for c in columns))
            lines += [f"  {truth:<12} " + "  ".join(f"{row[c]:>8}" for c in columns) for truth, row in table.items()]
    lines += _end_mark_table(result["end_mark"])
    lines.append(f"model call ms {_fmt(result['model_ms'])}, whisper on the pause ms {_fmt(result['stt_ms'])}, "
                 f"pitch contour CPU ms {_fmt(result['prosody_cpu_ms'])}")
    return "\n".join(lines)


def _end_mark_table(end_mark: dict[str, Any]) -> list[str]:
    """The end-mark cue's rows (all conditions) as text."""
    lines = [f"end-mark cue (default policy; {end_mark['pauses_scored']} of {end_mark['pauses']} pauses scored; "
             f"chosen on the tuning part: {end_mark['chosen']}): threshold part  split  cut  finished waited  "
             "ends waited  delay real"]
    for r in end_mark["rows"]:
        if r["condition"] == "all":
            real = r["real"]
            lines.append(f"  {r['end_mark_min_p']:<4} {r['part']:<5} {real['split']:>3}/{real['paused']:<4} "
                         f"{real['cut']:>3} {real['finished_waited']:>4}/{real['finished']:<4} "
                         f"{real['ends_waited']:>4}/{real['ends']:<4} {_fmt(real['finished_delay_ms'])}")
    return lines


def _fmt(stats: dict[str, float | None]) -> str:
    """'median / p95' or '-'."""
    return "-" if stats["median"] is None else f"{stats['median']:.0f} / {stats['p95']:.0f}"
