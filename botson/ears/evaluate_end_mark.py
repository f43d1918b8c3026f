"""Whisper's end-mark probability as an end-of-turn cue, replayed on the turn set's recorded pauses.

Each pause transcript carries the probability Whisper gave, at its final mark, to
ending the sentence (stt.Transcript.end_p). The default policy is replayed with
finished-looking words below a threshold waiting the unsure silence: per part and
condition, the splits at mid-sentence pauses, the finished turns cut, the ends made
to wait (1.1 s or more of silence after the last word: finished items, and every
end including those of the paused items) and the end delay. The threshold is chosen
on the tuning part only (instant engines, a wait counted as a split: both cost the
person a turn), the held-out part is reported apart. The other direction
(sure_mark_report): a sure end mark, or a middle rung without it, shortening the
wait the level tone and the opener rule impose, weighed with a split as three waits.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from typing import Any

from botson.ears.end_of_turn import UNSURE_SILENCE_MS, TurnPolicy
from botson.ears.evaluate_turns import Observed, replay, score
from botson.ears.turnset import held_out

THRESHOLDS = (0.0, 0.3, 0.4, 0.5, 0.6, 0.7)
"""End-mark probabilities tried (0: the cue off)."""
WAITED_MS = 1100.0
"""An end decided this long or longer after the last word made the person wait (the unsure 1.2 s)."""


def waits(policy: TurnPolicy, observed: list[Observed], real: bool) -> tuple[int, int]:
    """Ends made to wait WAITED_MS or more: of the finished items, and of every item's end."""
    delays = [(o.paused, replay(policy, o, real).delay_ms or 0.0) for o in observed]
    return sum(not paused and d >= WAITED_MS for paused, d in delays), sum(d >= WAITED_MS for _p, d in delays)


def row(policy: TurnPolicy, observed: list[Observed]) -> dict[str, Any]:
    """Confusion of one policy on some observations, real and instant engines."""
    out: dict[str, Any] = {}
    for timing, real in (("real", True), ("ideal", False)):
        s = score(policy, observed, real)
        finished_waits, all_waits = waits(policy, observed, real)
        out[timing] = {"split": s["split_paused"], "paused": s["paused"], "cut": s["cut_finished"],
                       "finished": s["finished"], "finished_waited": finished_waits, "ends_waited": all_waits,
                       "ends": len(observed), "finished_delay_ms": s["finished_delay_ms"]}
    return out


def cost(result: dict[str, Any]) -> int:
    """What the choice minimises: splits, cut finished turns and ends made to wait (instant engines)."""
    ideal = result["ideal"]
    return int(ideal["split"] + ideal["cut"] + ideal["ends_waited"])


def end_mark_report(observed: list[Observed], base: TurnPolicy | None = None) -> dict[str, Any]:
    """Each threshold per part and condition, and the threshold the tuning part chooses."""
    base = base or TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS)
    conditions = sorted({o.condition for o in observed}) + ["all"]
    rows = []
    for threshold, part, condition in itertools.product(THRESHOLDS, ("tune", "held"), conditions):
        subset = [o for o in observed if held_out(o.item.id) == (part == "held") and condition in ("all", o.condition)]
        if subset:
            rows.append({"end_mark_min_p": threshold, "part": part, "condition": condition,
                         **row(replace(base, end_mark_min_p=threshold), subset)})
    tuning = {r["end_mark_min_p"]: cost(r) for r in rows if r["part"] == "tune" and r["condition"] == "all"}
    chosen = min(tuning, key=lambda t: (tuning[t], t)) if tuning else 0.0
    measured = [p.end_p for o in observed for p in o.pauses if p.end_p is not None]
    return {"rows": rows, "tuning_cost": [{"end_mark_min_p": t, "cost": c} for t, c in tuning.items()],
            "chosen": chosen, "pauses_scored": len(measured),
            "pauses": sum(len(o.pauses) for o in observed), "sure_mark": sure_mark_report(observed, base)}


SURE_MARKS = (0.7, 0.75, 0.8, 0.85, 0.9, 0.95)
"""End-mark probabilities tried as 'sure': at or above one, a level-toned or opener turn ends sooner."""
SURE_MARK_SILENCES_MS = (200, 700)
"""The silence a sure end mark ends the turn at: the clear-finish floor, or a middle one."""
SURE_MARK_RULES = (("level",), ("opener",), ("level", "opener"))
MIDDLE_RUNGS_MS = (900, 1000, 1100)
"""Without end_p: the silence every level-toned finished-looking turn waits instead of the unsure 1.2 s."""
SPLIT_WAITS = 3
"""A split (or a cut finished turn) weighs this many unsure waits: answering half a sentence costs the person more."""
MIN_GAIN_S = 3.0
"""A rule is chosen only when it saves at least this much on the tuning part (one split's weight: a smaller gain
is one or two turns of a synthetic set)."""


def sure_mark_candidates(base: TurnPolicy) -> list[tuple[str, TurnPolicy]]:
    """The default, each sure-mark rule, and each middle rung without the end mark, by name."""
    out = [("off", base)]
    for rules, silence_ms, threshold in itertools.product(SURE_MARK_RULES, SURE_MARK_SILENCES_MS, SURE_MARKS):
        out.append((f"{'+'.join(rules)} p>={threshold} at {silence_ms}",
                    replace(base, sure_mark_p=threshold, sure_mark_silence_ms=silence_ms, sure_mark_rules=rules)))
    out += [(f"level rung {ms}", replace(base, level_silence_ms=ms)) for ms in MIDDLE_RUNGS_MS]
    return out


def weighed_s(policy: TurnPolicy, observed: list[Observed]) -> float:
    """Seconds the person waits beyond the clear-finish floor, over every end, plus SPLIT_WAITS unsure waits per
    split or cut turn (instant engines). Seconds, not a count of waits: a middle rung shortens a wait, it does
    not remove it."""
    unsure_s = (policy.end_silence_ms - policy.min_silence_ms) / 1000
    total = 0.0
    for o in observed:
        outcome = replay(policy, o, real=False)
        if outcome.split:
            total += SPLIT_WAITS * unsure_s
        elif outcome.delay_ms is not None:
            total += max(0.0, outcome.delay_ms - policy.min_silence_ms) / 1000
    return round(total, 1)


def sure_mark_report(observed: list[Observed], base: TurnPolicy) -> dict[str, Any]:
    """A sure end mark (or a middle rung) shortening the level tone's and the opener rule's wait, per part and
    condition; the tuning part chooses (weighed_s), the held-out part is reported apart."""
    conditions = sorted({o.condition for o in observed}) + ["all"]
    rows, weighed = [], {}
    for (name, policy), part in itertools.product(sure_mark_candidates(base), ("tune", "held")):
        in_part = [o for o in observed if held_out(o.item.id) == (part == "held")]
        weighed[name, part] = weighed_s(policy, in_part)
        for condition in conditions:
            subset = [o for o in in_part if condition in ("all", o.condition)]
            if subset:
                rows.append({"rule": name, "part": part, "condition": condition, **row(policy, subset)})
    tuning = {name: w for (name, part), w in weighed.items() if part == "tune"}
    best = min(tuning, key=lambda name: (tuning[name], name != "off"))  # a tie: the earlier (simpler) candidate
    chosen = best if tuning[best] <= tuning["off"] - MIN_GAIN_S else "off"
    return {"rows": rows, "split_waits": SPLIT_WAITS, "best": best, "chosen": chosen,
            "weighed_s": [{"rule": name, "part": part, "seconds": w} for (name, part), w in weighed.items()]}
