"""`botson eval brain|ears|eyes`: measure an organ on the project's test sets."""

from __future__ import annotations

import importlib
from typing import Any

EVAL_TARGETS = {"brain": "botson.brain.evaluate", "ears": "botson.ears.evaluate", "duplex": "botson.ears.duplex_cli",
                "eyes": "botson.eyes.evaluate"}
"""Each target module defines add_arguments(parser) and run(args) -> int."""


def register(subparsers: Any) -> None:
    """Add `botson eval` and one sub-command per target whose module exists."""
    parser = subparsers.add_parser("eval", help="measure an organ (brain, ears, duplex, eyes)")
    targets = parser.add_subparsers(dest="target", metavar="TARGET", required=True)
    for name, module_name in EVAL_TARGETS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name != module_name:
                raise
            continue
        sub = targets.add_parser(name, help=(module.__doc__ or "").strip().splitlines()[0])
        module.add_arguments(sub)
        sub.set_defaults(func=module.run)


