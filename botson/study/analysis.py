"""From a study and its data to every number of the report (no drawing, no HTML here)."""

from __future__ import annotations

import statistics
from collections import Counter
from dataclasses import dataclass, field
from datetime import datetime

from botson.study.data import Dataset
from botson.study.model import Study, SurveyItem
from botson.study.stats import (
    Describe,
    KruskalWallis,
    RankSum,
    SignedRank,
    describe,
    kruskal_wallis,
    rank_sum,
    signed_rank,
)


@dataclass(frozen=True)
class ItemResult:
    """One scaled item: its answers by participant and their descriptives."""

    item: SurveyItem
    values: dict[str, float]
    stats: Describe


@dataclass(frozen=True)
class PairResult:
    """Two items rating two conditions, compared within participants."""

    pair: str
    first: ItemResult
    second: ItemResult
    test: SignedRank | None


@dataclass(frozen=True)
class OrderEffect:
    """One scaled item compared between the order groups (by the condition met first)."""

    item: SurveyItem
    groups: tuple[str, ...]
    test: RankSum | KruskalWallis | None
    """Mann-Whitney for two groups, Kruskal-Wallis for more."""


@dataclass(frozen=True)
class ConditionMeasures:
    """Objective measures of one condition from the turn logs."""

    condition: str
    conversations: int
    turns: int
    minutes: float
    turns_per_minute: float
    latency_ms: Describe
    """Voice-to-voice latency: timings_ms.first_audio, from the end of the person's speech."""
    words_per_reply: Describe
    gestures: int

    @property
    def gestures_per_turn(self) -> float:
        """Gestures played per turn."""
        return self.gestures / self.turns if self.turns else 0.0


@dataclass
class Analysis:
    """Everything the report shows."""

    study: Study
    participants: list[str]
    orders: dict[str, tuple[str, ...]]
    items: dict[str, ItemResult] = field(default_factory=dict)
    pairs: list[PairResult] = field(default_factory=list)
    neutral: dict[str, SignedRank | None] = field(default_factory=dict)
    choices: dict[str, Counter[str]] = field(default_factory=dict)
    order_effects: list[OrderEffect] = field(default_factory=list)
    measures: list[ConditionMeasures] = field(default_factory=list)
    open_answers: dict[str, list[tuple[str, str]]] = field(default_factory=dict)

    def order_counts(self) -> Counter[tuple[str, ...]]:
        """How many participants had each order."""
        return Counter(self.orders.values())


def analyse(study: Study, data: Dataset) -> Analysis:
    """All results for one study's data."""
    data = data.for_study(study.name)
    people = data.participants()
    result = Analysis(study, people, {p: data.order_of(p, study) for p in people})
    for item in study.items:
        _analyse_item(result, item, data)
    result.pairs = _pairs(result)
    result.order_effects = _order_effects(result)
    result.measures = [_measures(data, c.name) for c in study.conditions]
    return result


def _analyse_item(result: Analysis, item: SurveyItem, data: Dataset) -> None:
    """File one item's answers under its kind."""
    answers = {p: a for p in result.participants if (a := data.answer(p, item.id)) not in (None, "")}
    if item.scaled:
        values = {p: float(a) for p, a in answers.items()}
        result.items[item.id] = ItemResult(item, values, describe(list(values.values())))
        if item.kind == "preference":
            middle = (1 + item.points) / 2
            result.neutral[item.id] = signed_rank([v - middle for v in values.values()])
    elif item.kind == "choice":
        counts: Counter[str] = Counter({o: 0 for o in item.options})
        counts.update(answers.values())  # update keeps the options nobody chose, at 0
        result.choices[item.id] = counts
    else:
        result.open_answers[item.id] = list(answers.items())


def _pairs(result: Analysis) -> list[PairResult]:
    """Wilcoxon signed-rank for each pair, over participants who answered both."""
    found: dict[str, list[ItemResult]] = {}
    for r in result.items.values():
        if r.item.pair:
            found.setdefault(r.item.pair, []).append(r)
    pairs = []
    for name, (first, second) in found.items():
        both = [p for p in first.values if p in second.values]
        pairs.append(PairResult(name, first, second, signed_rank([first.values[p] - second.values[p] for p in both])))
    return pairs


def _order_effects(result: Analysis) -> list[OrderEffect]:
    """Each scaled item between the groups of participants who met a different condition first."""
    groups = sorted({o[0] for o in result.orders.values() if o})
    if len(groups) < 2:
        return []
    effects = []
    for r in result.items.values():
        split = [[v for p, v in r.values.items() if result.orders[p][0] == g] for g in groups]
        test = rank_sum(split[0], split[1]) if len(groups) == 2 else kruskal_wallis(split)
        effects.append(OrderEffect(r.item, tuple(f"{g} first" for g in groups), test))
    return effects


def _minutes(conversation: dict[str, object], turn_times: list[str]) -> float:
    """Length of a conversation in minutes: start to end, else start to its last turn."""
    start, end = conversation.get("started_at"), conversation.get("ended_at") or (turn_times[-1] if turn_times else None)
    if not start or not end:
        return 0.0
    return max(0.0, (datetime.fromisoformat(str(end)) - datetime.fromisoformat(str(start))).total_seconds() / 60)


def _measures(data: Dataset, condition: str) -> ConditionMeasures:
    """Turns per minute, voice-to-voice latency, words per reply and gestures of one condition."""
    conversations = [c for c in data.conversations if c["tags"].get("condition") == condition]
    rates, minutes, turns = [], 0.0, []
    for c in conversations:
        mine = [t for t in data.turns if t["conversation_id"] == c["id"]]
        length = _minutes(c, [t["at"] for t in mine])
        minutes += length
        turns += mine
        if length > 0:
            rates.append(len(mine) / length)
    latencies = [float(t["timings"]["first_audio"]) for t in turns if "first_audio" in t["timings"]]
    words = [float(len(str(t["reply"] or "").split())) for t in turns]
    gestures = sum(1 for t in turns if t.get("gesture"))
    return ConditionMeasures(condition, len(conversations), len(turns), minutes,
                             statistics.fmean(rates) if rates else 0.0, describe(latencies), describe(words), gestures)
