"""Measure the end-of-turn decision on the turn set: delay on finished turns, splits at mid-sentence pauses.

Each file goes through the real endpointer (webrtc VAD, noise gate) with an
observer in place of the decision: at every pause it records, at 200 ms of
silence, the turn model's probability, the eager transcript of the audio so
far, how long each took, and how long the pause really lasted. A TurnPolicy is
then replayed on those pauses: the turn ends at the first pause that lasts
the silence the policy needs. "real" puts the measured model and whisper time
back (before the model answers, the policy has no probability; before whisper,
no words); "ideal" takes both as instant. That replay sweeps the thresholds.
"""

from __future__ import annotations

import itertools
import statistics
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.end_of_turn import JUDGE_AT_MS, UNSURE_SILENCE_MS, TurnPolicy
from botson.ears.metrics import percentile
from botson.ears.testset import Item
from botson.ears.turn import looped, words_verdict

NEVER_MS = 10**9


@dataclass
class Pause:
    """One pause the endpointer saw, judged at JUDGE_AT_MS of silence."""

    length_ms: float
    """Silence from the last voiced frame to the next one (or to the end of the file)."""
    final: bool
    """The pause after the last word: the turn really is over."""
    probability: float
    text: str
    model_ms: float
    stt_ms: float


@dataclass
class Observed:
    """One file's pauses, in order."""

    item: Item
    condition: str
    pauses: list[Pause] = field(default_factory=list)

    @property
    def paused(self) -> bool:
        """The item holds a pause inside its sentence."""
        return len(self.item.phrases_ms) > 1


class _Observer:
    """Stands in for EndOfTurn: records each pause's judgement and never ends the turn."""

    def __init__(self, model: Any, stt: Any, clock_ms: Any) -> None:
        self.model, self.stt, self.clock_ms = model, stt, clock_ms
        self.seen: list[tuple[float, float, str, float, float]] = []
        self.probability: float | None = None
        self.words = None

    def pause(self, samples: np.ndarray) -> None:
        """Judge the audio so far with the model and the recogniser, timing both."""
        start = time.perf_counter()
        probability = self.model.probability(samples.astype(np.float32) / 32768.0)
        model_ms = (time.perf_counter() - start) * 1000
        start = time.perf_counter()
        transcribe = getattr(self.stt, "transcribe_raw", None) or getattr(self.stt, "transcribe", None)
        text = transcribe(Audio(samples, SPEECH_RATE_HZ)) if transcribe is not None else ""
        self.seen.append((self.clock_ms(), probability, text, model_ms, (time.perf_counter() - start) * 1000))

    def resume(self) -> None:
        """Nothing to undo."""

    def silence_needed_ms(self) -> int:
        """Never end: every pause gets observed."""
        return NEVER_MS


async def observe(folder: Path, item: Item, condition: str, model: Any, stt: Any) -> Observed:
    """Run one file through the endpointer and collect its pauses."""
    from botson.config import EarsConfig
    from botson.ears import make_endpointer
    from botson.ears.sources import WavSource

    source = WavSource(folder / item.files[condition], realtime=False)
    endpointer = make_endpointer(EarsConfig(max_utterance_ms=60000), NEVER_MS)
    voiced_ends: list[float] = []
    original = endpointer.vad.is_speech
    position = [float(getattr(source, "position_ms", 0.0))]
    observer = _Observer(model, stt, lambda: position[0])
    endpointer.end_of_turn = observer  # type: ignore[assignment]

    def tracking(frame: np.ndarray) -> bool:
        voiced = original(frame)
        position[0] += 20.0
        if voiced:
            voiced_ends.append(position[0])
        return voiced

    endpointer.vad.is_speech = tracking  # type: ignore[method-assign]
    await endpointer.listen(source, lambda _event: None)
    return Observed(item, condition, [_pause(item, voiced_ends, seen) for seen in observer.seen])


def _pause(item: Item, voiced_ends: list[float], seen: tuple) -> Pause:
    """A Pause from the observer's record: its real length from the voiced frames around it."""
    at_ms, probability, text, model_ms, stt_ms = seen
    last_voiced = at_ms - JUDGE_AT_MS
    later = [v for v in voiced_ends if v > at_ms]
    length = (later[0] - 20 - last_voiced) if later else NEVER_MS
    final = last_voiced >= item.phrases_ms[-1][1] - 150 or not later
    return Pause(length, final, probability, text, model_ms, stt_ms)


def end_ms(policy: TurnPolicy, pause: Pause, real: bool) -> float:
    """Silence after which the policy ends the turn at this pause (model and words arrive when measured)."""
    model_at = JUDGE_AT_MS + (pause.model_ms if real else 0.0)
    words_at = JUDGE_AT_MS + (pause.stt_ms if real else 0.0)
    verdict, loop = words_verdict(pause.text), looped(pause.text)
    moments = sorted({float(JUDGE_AT_MS), model_at, words_at}) + [float(NEVER_MS)]
    for begin, finish in zip(moments, moments[1:], strict=False):
        knows_words = begin >= words_at
        needed = policy.silence_needed_ms(pause.probability if begin >= model_at else None,
                                          verdict if knows_words else None, knows_words, loop and knows_words)
        if max(begin, needed) < finish:
            return max(begin, float(needed))
    return float(NEVER_MS)


@dataclass
class Outcome:
    """One file under one policy."""

    split: bool
    """Ended at a pause that was not the end."""
    delay_ms: float | None
    """Silence after the last word before the end was declared (None when split)."""


def replay(policy: TurnPolicy, observed: Observed, real: bool = True) -> Outcome:
    """Where the policy would have ended this file's turn."""
    for pause in observed.pauses:
        ends = end_ms(policy, pause, real)
        if ends <= pause.length_ms:
            return Outcome(split=not pause.final, delay_ms=ends if pause.final else None)
    return Outcome(split=False, delay_ms=None)


def score(policy: TurnPolicy, observed: list[Observed], real: bool = True) -> dict[str, Any]:
    """Splits and delays of a policy over the set."""
    outcomes = [(o, replay(policy, o, real)) for o in observed]
    finished = [out.delay_ms for o, out in outcomes if not o.paused and out.delay_ms is not None]
    every_end = [out.delay_ms for _o, out in outcomes if out.delay_ms is not None]
    return {
        "split_paused": sum(out.split for o, out in outcomes if o.paused),
        "paused": sum(o.paused for o in observed),
        "cut_finished": sum(out.split for o, out in outcomes if not o.paused),
        "finished": sum(not o.paused for o in observed),
        "finished_delay_ms": _stats(finished),
        "all_delay_ms": _stats(every_end),
    }


def _stats(values: list[float]) -> dict[str, float | None]:
    """Median and p95."""
    if not values:
        return {"median": None, "p95": None}
    p95 = percentile(values, 95)
    return {"median": round(statistics.median(values), 1), "p95": None if p95 is None else round(p95, 1)}


def confusion(observed: list[Observed], threshold: float = 0.5) -> dict[str, dict[str, int]]:
    """The model alone at 200 ms of silence: the turn's truth (end / mid-sentence pause) against its verdict."""
    table = {"end": {"complete": 0, "incomplete": 0}, "mid-sentence": {"complete": 0, "incomplete": 0}}
    for o in observed:
        for pause in o.pauses:
            row = table["end" if pause.final else "mid-sentence"]
            row["complete" if pause.probability > threshold else "incomplete"] += 1
    return table


def sweep(observed: list[Observed], base: TurnPolicy) -> list[tuple[TurnPolicy, dict[str, Any]]]:
    """Every threshold combination, fewest splits then the lowest median delay on finished turns first."""
    rows = []
    for sure_p in (0.9, 0.95, 1.01):
        for finished_p in (0.5, 0.7, 0.9, 1.01):
            for unfinished_p in (0.0, 0.05, 0.1, 0.2, 0.3, 0.5):
                for unsure_ms, looped_p in itertools.product((800, 1000, 1200), (0.8, 0.9, 1.01)):
                    policy = replace(base, sure_p=sure_p, finished_p=finished_p, unfinished_p=unfinished_p,
                                     end_silence_ms=unsure_ms, looped_p=looped_p)
                    rows.append((policy, score(policy, observed)))
    return sorted(rows, key=lambda r: (r[1]["split_paused"] + r[1]["cut_finished"],
                                       r[1]["finished_delay_ms"]["median"] or NEVER_MS))


POLICIES = {
    "silence 800 ms": TurnPolicy(sure_p=2.0, finished_p=2.0, unfinished_p=-1.0, wait_for_words=False),
    "words": TurnPolicy(sure_p=2.0, finished_p=2.0, unfinished_p=0.0, end_silence_ms=UNSURE_SILENCE_MS),
    "model": TurnPolicy(sure_p=2.0, finished_p=0.5, unfinished_p=0.0),
    "model + words (default)": TurnPolicy(end_silence_ms=UNSURE_SILENCE_MS),
}
"""What is compared (the 'model' row reads the probability alone: the words are ignored by a policy that
treats them as unknown, see _model_only)."""


def _model_only(observed: list[Observed]) -> list[Observed]:
    """The same pauses with no words, so only the model's probability decides."""
    return [replace(o, pauses=[replace(p, text="", stt_ms=0.0) for p in o.pauses]) for o in observed]


async def observe_set(args: Any) -> list[Observed]:
    """Every item of the turn set in every condition asked for."""
    from botson.config import EarsConfig
    from botson.ears.stt import make_stt
    from botson.ears.turn import SmartTurnModel
    from botson.ears.turnset import CONDITIONS, build

    folder, items = build(Path(args.dir) if args.dir else None)
    items = items[: args.limit] if args.limit else items
    model = SmartTurnModel()
    stt = make_stt(EarsConfig(whisper_model=args.whisper_model, whisper_short_input=args.whisper_window == "short"))
    conditions = [c for c in args.conditions.split(",") if c in CONDITIONS]
    return [await observe(folder, item, c, model, stt) for c in conditions for item in items]


def report(observed: list[Observed]) -> dict[str, Any]:
    """Each policy per condition (real and ideal timing), the model's confusion table, the best sweep rows."""
    conditions = sorted({o.condition for o in observed}) + ["all"]
    rows = []
    for name, policy in POLICIES.items():
        for condition in conditions:
            subset = [o for o in observed if condition in ("all", o.condition)]
            subset = _model_only(subset) if name in ("model", "silence 800 ms") else subset
            rows.append({"policy": name, "condition": condition, "real": score(policy, subset),
                         "ideal": score(policy, subset, real=False)})
    best = [{"policy": p.__dict__, **s} for p, s in sweep(observed, TurnPolicy())[:5]]
    timings = [p.model_ms for o in observed for p in o.pauses], [p.stt_ms for o in observed for p in o.pauses]
    return {"rows": rows, "confusion_model_at_200ms": confusion(observed), "sweep_best": best,
            "model_ms": _stats(timings[0]), "stt_ms": _stats(timings[1])}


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
             f"{'policy':<24} {'condition':<9} {'split/paused':>12} {'cut/finished':>12} "
             f"{'delay real':>14} {'delay ideal':>14} {'splits ideal':>12}"]
    for r in result["rows"]:
        real, ideal = r["real"], r["ideal"]
        lines.append(f"{r['policy']:<24} {r['condition']:<9} {real['split_paused']:>5}/{real['paused']:<6} "
                     f"{real['cut_finished']:>5}/{real['finished']:<6} {_fmt(real['finished_delay_ms']):>14} "
                     f"{_fmt(ideal['finished_delay_ms']):>14} {ideal['split_paused']:>12}")
    c = result["confusion_model_at_200ms"]
    lines.append("model alone at 200 ms of silence (p > 0.5 = complete):  complete  incomplete")
    lines += [f"  {truth:<12} {c[truth]['complete']:>40} {c[truth]['incomplete']:>11}" for truth in c]
    lines.append(f"model call ms {_fmt(result['model_ms'])}, whisper on the pause ms {_fmt(result['stt_ms'])}")
    return "\n".join(lines)


def _fmt(stats: dict[str, float | None]) -> str:
    """'median / p95' or '-'."""
    return "-" if stats["median"] is None else f"{stats['median']:.0f} / {stats['p95']:.0f}"
