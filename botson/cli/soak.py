"""`botson soak --turns N [--audio] [--faults RATE] [--json]`: a long run with faults; leaks and slow-downs."""

from __future__ import annotations

import argparse
import json
from typing import Any

from botson.cli.stop import run_stoppable
from botson.errors import ConfigError


def register(subparsers: Any) -> None:
    """Add `botson soak`."""
    parser = subparsers.add_parser("soak", help="many scripted turns with injected faults: failed turns, "
                                                "memory, descriptors, threads, first-audio drift")
    parser.add_argument("--turns", type=int, default=200, help="turns to run (default 200)")
    parser.add_argument("--audio", action="store_true", help="spoken turns through the fake mic (whisper)")
    parser.add_argument("--faults", type=float, default=0.0, metavar="RATE",
                        help="share of model requests and spoken sentences that fail, 0 to 1 (default 0)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the fault draws (default 1)")
    parser.add_argument("--voice", default="profile", help="voice engine: profile, piper, espeak")
    parser.add_argument("--out", help="folder for the soak's log (default: a new temporary folder)")
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the soak; exit 1 when a turn went unanswered."""
    from pathlib import Path

    from botson.reliability.soak import run_soak

    if args.turns < 1:
        raise ConfigError(f"--turns {args.turns}: allowed values are whole numbers from 1")
    if not 0.0 <= args.faults <= 1.0:
        raise ConfigError(f"--faults {args.faults}: allowed values are from 0 to 1 (0.1 is 10%)")
    report = run_stoppable(run_soak(args.turns, args.audio, args.faults, args.seed, args.voice,
                                    Path(args.out) if args.out else None))
    if args.json:
        print(json.dumps(report))
    else:
        for key, value in report.items():
            print(f"{key:<30} {value}")
    return 1 if report["failed_turns"] else 0
