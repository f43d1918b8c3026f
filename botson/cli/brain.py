"""`botson brain parse`: check what the reply parser makes of a model's raw output."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any


def register(subparsers: Any) -> None:
    """Add `botson brain parse`."""
    parser = subparsers.add_parser("brain", help="the LLM brain: parse a raw model reply")
    actions = parser.add_subparsers(dest="brain_action", metavar="ACTION", required=True)
    parse = actions.add_parser("parse", help="read a raw model reply on stdin, print the parsed reply as JSON")
    parse.add_argument("--profile", help="profile whose sentiments apply (default: the config's)")
    parse.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Parse stdin and print {response, sentiment, repaired}."""
    from botson.brain.parse import parse_reply
    from botson.config import load_config
    from botson.profile import load_profile

    name = args.profile or load_config(getattr(args, "config", None)).profile
    parsed = parse_reply(sys.stdin.read(), load_profile(name))
    print(json.dumps(parsed.to_dict(), ensure_ascii=False))
    return 0
