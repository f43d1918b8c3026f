"""`botson study legibility-run|legibility-report`: the gesture legibility task of the study kit."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def add_verbs(verbs: Any) -> None:
    """Add the two legibility verbs under `botson study`."""
    run = verbs.add_parser("legibility-run", help="show gestures to a participant and record the meaning they name")
    run.add_argument("task", metavar="TASK", help="the legibility task file (TOML)")
    run.add_argument("--participant", required=True, help="pseudonymous ID, e.g. P07")
    run.add_argument("--answers", required=True, help="CSV the answers are appended to")
    run.add_argument("--body", default="sim://", help="body URI: sim:// (watch it in `botson sim`), serial://auto, ...")
    run.set_defaults(func=run_legibility)
    rep = verbs.add_parser("legibility-report", help="accuracy per gesture and the confusion matrix")
    rep.add_argument("task", metavar="TASK", help="the legibility task file (TOML)")
    rep.add_argument("--answers", required=True, help="the answers CSV")
    rep.add_argument("--json", action="store_true", help="print JSON")
    rep.set_defaults(func=report_legibility)


def ask_on_terminal(choices: list[str]) -> str:
    """Print the numbered meanings and read the participant's number (blank or unreadable: no answer)."""
    for number, label in enumerate(choices, start=1):
        print(f"  {number}) {label}")
    print("What did the robot mean? ", end="", flush=True)
    line = sys.stdin.readline().strip()
    return choices[int(line) - 1] if line.isdigit() and 1 <= int(line) <= len(choices) else ""


def run_legibility(args: argparse.Namespace) -> int:
    """One participant's session."""
    import asyncio

    from botson.body.factory import make_body
    from botson.events import EventBus
    from botson.study.legibility import load_task, run_session

    task = load_task(args.task)

    async def session() -> int:
        body = make_body(args.body, EventBus())
        await body.start()
        try:
            return await run_session(task, args.participant, body, ask_on_terminal, Path(args.answers))
        finally:
            await body.close()

    trials = asyncio.run(session())
    print(f"\n{args.participant}: {trials} trials written to {args.answers}")
    return 0


def report_legibility(args: argparse.Namespace) -> int:
    """Print the report."""
    from botson.study.legibility import load_task, read_answers, report

    result = report(read_answers(Path(args.answers)), load_task(args.task))
    print(json.dumps(result.as_dict()) if args.json else result.text())
    return 0
