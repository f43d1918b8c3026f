"""Whisper's end-mark probability as an end-of-turn cue, replayed on the turn set's recorded pauses.

Each pause transcript carries the probability Whisper gave, at its final mark, to
ending the sentence (stt.Transcript.end_p). The default policy is replayed with
finished-looking words below a threshold waiting the unsure silence: per part and
condition, the splits at mid-sentence pauses, the finished turns cut, the ends made
to wait (1.1 s or more of silence after the last word: finished items, and every
end including those of the paused items) and the end delay. The threshold is chosen
on the tuning part only (instant engines, a wait counted as a split: both cost the
person a turn), the held-out part is reported apart.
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
            "pauses": sum(len(o.pauses) for o in observed)}
