"""Measure the brain on short conversations: recall of facts given earlier, sentiment, length, repeats.

Each conversation starts fresh; a turn may name words its reply must hold
(`recall`, any one of them) and words it must not (`not`, e.g. a name the
person took back), and say that memory must leave it to the model
(`"from_memory": false`: a question that only looks like asking back). None of
the names or facts appear in a profile's examples. A repeat is a sentence the
person hears a second time within the robot's recent replies, counted sentence
by sentence as they are heard (repeats.py), the offer to go on included.
"""

from __future__ import annotations

import json
import re
import time
from dataclasses import asdict, dataclass, field
from importlib import resources
from typing import Any

from botson.brain.brain import Brain
from botson.brain.budget import OFFERS_MORE, word_count
from botson.brain.repeats import RecentSentences, heard_sentences, said_keys, sentence_key
from botson.events import ReplyDone

LONG_REPLY_WORDS = 30
"""The paper's limit: a reply over this many words counts as too long."""


@dataclass(frozen=True)
class Turn:
    """What the person says, the sentiments that fit it, and what the reply must (not) mention."""

    say: str
    sentiment: tuple[str, ...]
    recall: tuple[str, ...] = ()
    not_: tuple[str, ...] = ()
    from_memory: bool | None = None
    """False: memory must not answer this turn (the model should); None: either may."""


@dataclass(frozen=True)
class Dialogue:
    """One short conversation of the set."""

    id: str
    turns: tuple[Turn, ...]
    held_out: bool = False
    """Written after the memory rules and the sentiment cues, never tuned on (conversations that were are
    marked with the session that tuned on them, `tuned_in`)."""
    written_in: str = ""
    """The session that wrote a held-out conversation (each session's held-out set is reported on its own)."""


@dataclass
class TurnResult:
    """What the brain did with one turn."""

    dialogue: str
    held_out: bool
    say: str
    reply: str
    sentiment: str
    sentiment_ok: bool
    words: int
    recalled: bool | None
    """None when the turn asks nothing back."""
    wrongly_from_memory: bool | None
    """None unless the turn is one memory must leave to the model; True when memory answered it anyway."""
    repeats: int
    """Sentences the robot had already said in this reply or its recent ones, as heard."""
    total_ms: float
    written_in: str = ""


@dataclass
class DialogueReport:
    """The figures of the conversation set."""

    conversations: int
    turns: int
    recall_pct: float
    recall_asked: int
    recall_held_out_pct: float
    """Recall on the held-out conversations alone (phrasings the memory rules were not made from)."""
    sentiment_agreement_pct: float
    sentiment_held_out_pct: float
    """Sentiment agreement on the held-out conversations alone."""
    mean_words: float
    replies_over_30_words: int
    repeated_sentences: int
    wrong_memory_answers: int
    """Turns that memory must leave to the model but answered itself."""
    model_turns_asked: int
    total_s: float
    held_out_sets: dict[str, dict[str, float]] = field(default_factory=dict)
    """Per session's held-out conversations: recall, ask-backs, sentiment, wrong memory answers."""
    results: list[TurnResult] = field(default_factory=list)

    def to_dict(self, with_results: bool = True) -> dict[str, Any]:
        """JSON-ready form."""
        data = asdict(self)
        if not with_results:
            data.pop("results")
        return data


def _as_tuple(value: Any) -> tuple[str, ...]:
    """A string or a list of strings as a tuple."""
    return (value,) if isinstance(value, str) else tuple(value or ())


def load_dialogues() -> list[Dialogue]:
    """The bundled conversation set."""
    text = resources.files("botson.brain").joinpath("conversation_set.json").read_text(encoding="utf-8")
    return [Dialogue(row["id"], tuple(Turn(t["say"], _as_tuple(t["sentiment"]), _as_tuple(t.get("recall")),
                                           _as_tuple(t.get("not")), t.get("from_memory")) for t in row["turns"]),
                     bool(row.get("held_out")), row.get("written_in", ""))
            for row in json.loads(text)]


def mentions(text: str, words: tuple[str, ...]) -> bool:
    """True when the text holds one of the words (whole word, any case)."""
    return any(re.search(rf"\b{re.escape(w)}\b", text, re.IGNORECASE) for w in words)


def model_text(reply: str) -> str:
    """The reply without the brain's own offer to go on ('Shall I go on?')."""
    return next((reply.removesuffix(o).strip() for o in OFFERS_MORE if reply.endswith(o)), reply)


async def run_dialogue(brain: Brain, dialogue: Dialogue) -> list[TurnResult]:
    """One conversation, turn by turn, from a fresh start."""
    brain.new_conversation()
    recent = RecentSentences()
    results: list[TurnResult] = []
    for number, turn in enumerate(dialogue.turns, start=1):
        started_ms = time.monotonic_ns() / 1e6
        done = [e async for e in brain.respond(turn.say, number) if isinstance(e, ReplyDone)][-1]
        text = model_text(done.text)
        results.append(TurnResult(
            dialogue.id, dialogue.held_out, turn.say, done.text, done.sentiment, done.sentiment in turn.sentiment,
            word_count(text), _recalled(turn, text),
            None if turn.from_memory is not False else done.model == "memory",
            repeated(done.text, recent.keys()), time.monotonic_ns() / 1e6 - started_ms, dialogue.written_in))
        recent.add_reply([done.text])
    return results


def repeated(said: str, said_before: frozenset[str]) -> int:
    """How many sentences of a reply, as heard, the reply itself or the recent replies already made heard."""
    heard = set(said_before)
    count = 0
    for sentence in heard_sentences(said):
        count += sentence_key(sentence) in heard
        heard |= said_keys(sentence)
    return count


def _recalled(turn: Turn, text: str) -> bool | None:
    """Whether the reply names the fact asked back (and no taken-back one); None when nothing is asked back."""
    if not turn.recall:
        return None
    return mentions(text, turn.recall) and not mentions(text, turn.not_)


def summarise(dialogues: int, results: list[TurnResult]) -> DialogueReport:
    """The report's figures from the per-turn results."""
    n = max(len(results), 1)
    asked = [r.recalled for r in results if r.recalled is not None]
    held_out = [r.recalled for r in results if r.recalled is not None and r.held_out]
    held = [r for r in results if r.held_out]
    model_turns = [r.wrongly_from_memory for r in results if r.wrongly_from_memory is not None]
    return DialogueReport(
        conversations=dialogues, turns=len(results),
        recall_pct=round(100 * sum(asked) / max(len(asked), 1), 1), recall_asked=len(asked),
        recall_held_out_pct=round(100 * sum(held_out) / max(len(held_out), 1), 1),
        sentiment_agreement_pct=round(100 * sum(r.sentiment_ok for r in results) / n, 1),
        sentiment_held_out_pct=round(100 * sum(r.sentiment_ok for r in held) / max(len(held), 1), 1),
        mean_words=round(sum(r.words for r in results) / n, 1),
        replies_over_30_words=sum(r.words > LONG_REPLY_WORDS for r in results),
        repeated_sentences=sum(r.repeats for r in results),
        wrong_memory_answers=sum(bool(w) for w in model_turns), model_turns_asked=len(model_turns),
        total_s=round(sum(r.total_ms for r in results) / 1000, 2),
        held_out_sets={name: _set_figures([r for r in held if (r.written_in or "s4") == name])
                       for name in sorted({r.written_in or "s4" for r in held})}, results=results)


def _set_figures(results: list[TurnResult]) -> dict[str, float]:
    """Recall, ask-backs, sentiment agreement and wrong memory answers of one held-out set."""
    asked = [r.recalled for r in results if r.recalled is not None]
    return {"recall_pct": round(100 * sum(asked) / max(len(asked), 1), 1), "recall_asked": len(asked),
            "sentiment_pct": round(100 * sum(r.sentiment_ok for r in results) / max(len(results), 1), 1),
            "wrong_memory_answers": sum(bool(r.wrongly_from_memory) for r in results)}


async def evaluate_dialogues(brain: Brain, dialogues: list[Dialogue]) -> DialogueReport:
    """Run every conversation through the brain and summarise."""
    results: list[TurnResult] = []
    for dialogue in dialogues:
        results += await run_dialogue(brain, dialogue)
    return summarise(len(dialogues), results)


def format_dialogue_report(report: DialogueReport, verbose: bool = False) -> str:
    """The report as a few readable lines (one per turn when verbose)."""
    lines = [f"conversations: {report.conversations} ({report.turns} turns, {report.recall_asked} ask back)",
             f"  recall of earlier facts   {report.recall_pct:5.1f} %",
             f"    on held-out phrasings   {report.recall_held_out_pct:5.1f} %",
             f"  sentiment agreement       {report.sentiment_agreement_pct:5.1f} %",
             f"    on held-out turns       {report.sentiment_held_out_pct:5.1f} %",
             f"  mean words per reply      {report.mean_words:5.1f}",
             f"  replies over 30 words     {report.replies_over_30_words:5d}",
             f"  repeated sentences        {report.repeated_sentences:5d}",
             f"  answered from memory, not asked back {report.wrong_memory_answers} of {report.model_turns_asked}",
             *(f"  held out in {name}: recall {f['recall_pct']:.1f} % of {f['recall_asked']:.0f}, "
               f"sentiment {f['sentiment_pct']:.1f} %, wrong memory answers {f['wrong_memory_answers']:.0f}"
               for name, f in report.held_out_sets.items()),
             f"  total time                {report.total_s:.1f} s"]
    if verbose:
        for r in report.results:
            mark = {None: "   ", True: "ok ", False: "MIS"}[r.recalled]
            lines.append(f"  {mark} [{r.dialogue}] {r.sentiment:<8} {r.say!r} => {r.reply!r}")
    return "\n".join(lines)
