"""`botson soak --turns N [--audio] [--faults RATE] [--json]`: a long run with faults; leaks and slow-downs.

`botson soak --noise-minutes M`: hands-free in continuous noise instead (botson.reliability.noise_soak)."""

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
    parser.add_argument("--noise-minutes", type=float, metavar="M",
                        help="instead of turns: M minutes of hands-free listening in continuous noise, the person "
                             "speaking every --gap-s (false turns, missed words, memory, first audio)")
    parser.add_argument("--snr-db", type=float, default=10.0, help="with --noise-minutes: the person's speech "
                                                                   "above the noise, dB (default 10)")
    parser.add_argument("--gap-s", type=float, default=15.0, help="with --noise-minutes: seconds from one "
                                                                  "utterance of the person to the next (default 15)")
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the soak; exit 1 when a turn went unanswered."""
    from pathlib import Path

    from botson.reliability.soak import run_soak

    if args.noise_minutes is not None:
        return _noise(args)
    if args.turns < 1:
        raise ConfigError(f"--turns {args.turns}: allowed values are whole numbers from 1")
    if not 0.0 <= args.faults <= 1.0:
        raise ConfigError(f"--faults {args.faults}: allowed values are from 0 to 1 (0.1 is 10%)")
    report = run_stoppable(run_soak(args.turns, args.audio, args.faults, args.seed, args.voice,
                                    Path(args.out) if args.out else None))
    _print(report, args.json)
    return 1 if report["failed_turns"] else 0


def _noise(args: argparse.Namespace) -> int:
    """The hands-free noise soak; exit 1 when the robot answered noise or missed the person."""
    from pathlib import Path

    from botson.reliability.noise_soak import run_noise_soak

    if args.noise_minutes <= 0 or args.gap_s <= 0:
        raise ConfigError(f"--noise-minutes {args.noise_minutes} / --gap-s {args.gap_s}: allowed values are above 0")
    report = run_stoppable(run_noise_soak(args.noise_minutes, args.snr_db, args.gap_s, voice=args.voice,
                                          seed=args.seed, folder=Path(args.out) if args.out else None))
    _print(report, args.json)
    return 1 if report["false_turns"] or report["missed"] else 0


def _print(report: dict[str, Any], as_json: bool) -> None:
    """One JSON object, or one line a field."""
    if as_json:
        print(json.dumps(report))
        return
    for key, value in report.items():
        print(f"{key:<30} {value}")
