"""The `botson` command: every sub-command lives in its own module under botson.cli.

A module joins the CLI by defining `register(subparsers)`, which adds its
sub-parser and sets `func=run` (run(args) -> int exit code). BotsonError is
printed as one line and exits non-zero, with no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

import botson.cli
from botson import __version__
from botson.cli.stop import Stopped
from botson.errors import BotsonError
from botson.process_memory import limit_malloc_arenas

CONFIG_HELP = "path to botson.toml (default: $BOTSON_CONFIG or ./botson.toml)"


def _command_modules() -> list[str]:
    """Modules of botson.cli that define register()."""
    names = [m.name for m in pkgutil.iter_modules(botson.cli.__path__) if m.name not in ("main", "common")]
    return sorted(names)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = argparse.ArgumentParser(prog="botson", description="Botson, a low-cost LLM-powered social robot.")
    parser.add_argument("--version", action="version", version=f"botson {__version__}")
    parser.add_argument("--config", help=CONFIG_HELP)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _command_modules():
        module = importlib.import_module(f"botson.cli.{name}")
        register = getattr(module, "register", None)
        if register:
            register(subparsers)
    _accept_config_anywhere(parser)
    return parser


def _accept_config_anywhere(parser: argparse.ArgumentParser) -> None:
    """Let --config also follow a sub-command (`botson chat --config lab.toml`), at any depth.

    SUPPRESS as default: a sub-command without it keeps the value given before it.
    """
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in set(action.choices.values()):
                if "--config" not in sub._option_string_actions:
                    sub.add_argument("--config", default=argparse.SUPPRESS, help=CONFIG_HELP)
                _accept_config_anywhere(sub)


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, dispatch, and turn BotsonError into a one-line message."""
    limit_malloc_arenas()
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except BotsonError as exc:
        print(f"botson: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("botson: stopped", file=sys.stderr)
        return 130
    except Stopped:
        print("botson: stopped (SIGTERM)", file=sys.stderr)
        return 0
    except BrokenPipeError:  # `botson doctor | head -1`: the reader left; say nothing more
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
