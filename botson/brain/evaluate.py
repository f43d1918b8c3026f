"""Measure the brain on 32 utterances with expected sentiments: format validity, agreement, length, latency.

Each utterance is asked in a fresh conversation (so one confused reply doesn't
colour the next), with the configured model or --model, and the configured
profile or --profile. Times come from the brain's own events.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import asdict, dataclass, field
from importlib import resources
from typing import Any

from botson.brain.brain import Brain
from botson.brain.dialogue_eval import (
    DialogueReport,
    evaluate_dialogues,
    format_dialogue_report,
    load_dialogues,
)
from botson.brain.parse import is_clean_json, is_clean_reply
from botson.events import FirstToken, ReplyDone, StageError


@dataclass(frozen=True)
class Case:
    """One utterance and the sentiment a person would expect for it."""

    text: str
    sentiment: str
    topic: str = ""


@dataclass
class CaseResult:
    """What the brain did with one case."""

    text: str
    expected: str
    sentiment: str
    reply: str
    raw: str
    valid_json: bool
    """Clean in the format asked (JSON, or the tagged form) before any repair; the name is kept for old reports."""
    words: int
    first_token_ms: float | None
    total_ms: float
    errors: list[str] = field(default_factory=list)


@dataclass
class Report:
    """The numbers `botson eval brain` prints."""

    profile: str
    model: str
    cases: int
    json_valid_pct: float
    """Replies clean in the format asked (reply_format), before repair."""
    sentiment_agreement_pct: float
    mean_words: float
    median_first_token_ms: float | None
    total_s: float
    results: list[CaseResult] = field(default_factory=list)
    reply_format: str = "json"
    """The format the model was asked for (brain.reply_format, as the brain chose it for this model)."""

    def to_dict(self, with_results: bool = True) -> dict[str, Any]:
        """JSON-ready form."""
        data = asdict(self)
        if not with_results:
            data.pop("results")
        return data


def load_cases() -> list[Case]:
    """The bundled evaluation set (greetings, good and bad news, questions, crossword help, dance)."""
    text = resources.files("botson.brain").joinpath("eval_set.json").read_text(encoding="utf-8")
    return [Case(**row) for row in json.loads(text)]


async def run_case(brain: Brain, case: Case) -> CaseResult:
    """One utterance in a fresh conversation."""
    brain.new_conversation()
    started_ms = time.monotonic_ns() / 1e6
    first_ms: float | None = None
    done: ReplyDone | None = None
    errors: list[str] = []
    async for event in brain.respond(case.text, 1):
        if isinstance(event, FirstToken) and first_ms is None:
            first_ms = event.at_ms - started_ms
        elif isinstance(event, StageError):
            errors.append(event.message)
        elif isinstance(event, ReplyDone):
            done = event
    total_ms = time.monotonic_ns() / 1e6 - started_ms
    assert done is not None  # Brain.respond always ends with ReplyDone
    valid = _valid_reply(done, brain)
    return CaseResult(case.text, case.sentiment, done.sentiment, done.text, done.raw, valid,
                      len(done.text.split()), first_ms, total_ms, errors)


def _valid_reply(done: ReplyDone, brain: Brain) -> bool:
    """Validity in the format asked, before repair; a JSON reply the brain stopped early (text held) is judged
    as closed there (a tagged one needs no closing)."""
    reply_format = brain.reply_format_for(brain.backends[0]) if brain.backends else "json"
    if reply_format == "tagged" or is_clean_json(done.raw):
        return is_clean_reply(done.raw, brain.profile, reply_format)
        return True
    stopped = any(r.startswith("held ") for r in done.repaired)
    return stopped and (is_clean_json(done.raw + '"}') or is_clean_json(done.raw + "}"))


def summarise(profile: str, model: str, results: list[CaseResult]) -> Report:
    """The report's figures from the per-case results."""
    n = max(len(results), 1)
    firsts = [r.first_token_ms for r in results if r.first_token_ms is not None]
    return Report(profile=profile, model=model, cases=len(results),
                  json_valid_pct=round(100 * sum(r.valid_json for r in results) / n, 1),
                  sentiment_agreement_pct=round(100 * sum(r.sentiment == r.expected for r in results) / n, 1),
                  mean_words=round(sum(r.words for r in results) / n, 1),
                  median_first_token_ms=round(statistics.median(firsts), 1) if firsts else None,
                  total_s=round(sum(r.total_ms for r in results) / 1000, 2), results=results)


async def evaluate(brain: Brain, cases: list[Case], model: str) -> Report:
    """Run every case through the brain and summarise."""
    results = [await run_case(brain, case) for case in cases]
    report = summarise(brain.profile.name, model, results)
    report.reply_format = brain.reply_format_for(brain.backends[0]) if brain.backends else "json"
    return report


def format_report(report: Report, verbose: bool = False) -> str:
    """The report as a few readable lines (and one line per case when verbose)."""
    first = "n/a" if report.median_first_token_ms is None else f"{report.median_first_token_ms:.0f} ms"
    lines = [f"brain eval: profile {report.profile}, model {report.model}, {report.cases} utterances",
             f"  {report.reply_format.upper() + ' valid before repair':<26}{report.json_valid_pct:5.1f} %",
             f"  sentiment agreement       {report.sentiment_agreement_pct:5.1f} %",
             f"  mean words per reply      {report.mean_words:5.1f}",
             f"  time to first token       {first} (median)",
             f"  total time                {report.total_s:.1f} s"]
    if verbose:
        for r in report.results:
            mark = "ok " if r.sentiment == r.expected else "MIS"
            lines.append(f"  {mark} {r.expected:>8} -> {r.sentiment:<8} {r.text!r} => {r.reply!r}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `botson eval brain`."""
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--profile", help="profile to use (default: the config's)")
    parser.add_argument("--model", help="brain.model to use, e.g. embedded or openai:gpt-4o (no fallback)")
    parser.add_argument("--limit", type=int, default=0, help="only the first N utterances (and conversations)")
    parser.add_argument("--set", dest="which", choices=("all", "utterances", "conversations"), default="all",
                        help="the 32 single utterances, the short conversations (memory), or both")
    parser.add_argument("--verbose", "-v", action="store_true", help="one line per utterance")


def run(args: argparse.Namespace) -> int:
    """Build the brain from config and options, run the set, print the report."""
    import asyncio
    import dataclasses

    from botson.brain.factory import make_brain
    from botson.brain.remote import RemoteBackend
    from botson.config import load_config
    from botson.errors import ConfigError
    from botson.profile import load_profile

    config = load_config(getattr(args, "config", None))
    if args.model:
        config = dataclasses.replace(config, brain=dataclasses.replace(config.brain, model=args.model, fallback=()))
    brain = make_brain(config, load_profile(args.profile or config.profile))
    first = brain.backends[0]
    if isinstance(first, RemoteBackend) and first.missing_key():
        raise ConfigError(first.missing_key() or "")
    utterances, conversations = asyncio.run(_run_sets(brain, args, first.name))
    if args.json:
        data: dict[str, Any] = utterances.to_dict() if utterances else {"profile": brain.profile.name,
                                                                          "model": first.name}
        if conversations:
            data["conversations"] = conversations.to_dict()
        print(json.dumps(data, indent=1))
        return 0
    parts = [format_report(utterances, args.verbose)] if utterances else [
        f"brain eval: profile {brain.profile.name}, model {first.name}"]
    if conversations:
        parts.append(format_dialogue_report(conversations, args.verbose))
    print("\n".join(parts))
    return 0


async def _run_sets(brain: Brain, args: argparse.Namespace, model: str) -> tuple[Report | None, DialogueReport | None]:
    """The reports of the sets chosen with --set (None for a set not run)."""
    utterances = conversations = None
    await warm_up(brain)
    if args.which in ("all", "utterances"):
        utterances = await evaluate(brain, load_cases()[: args.limit or None], model)
    if args.which in ("all", "conversations"):
        conversations = await evaluate_dialogues(brain, load_dialogues()[: args.limit or None])
    return utterances, conversations


async def warm_up(brain: Brain) -> None:
    """One reply before measuring (as the robot does at start), so a cold model's first request is not scored."""
    async for _ in brain.respond("Hello."):
        pass
    brain.new_conversation()
