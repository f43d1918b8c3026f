"""Suite-wide setup: Botson's data folder points at a temporary directory, never at ~.

Ctrl-C is restored when the suite was started in the background by a
non-interactive shell (which ignores SIGINT, and an ignored signal is
inherited through exec): the CLI tests stop `botson sim` and friends with
SIGINT, as a user's Ctrl-C would.

hypothesis is imported here, at start: its pytest plugin otherwise imports it in the terminal
summary when no collected module did, under assertion rewriting, where CPython 3.11.7 raises
"AST constructor recursion depth mismatch" and the run exits 1 after every test passed.
"""

import os
import signal
import tempfile

import hypothesis  # noqa: F401

_HOME = tempfile.mkdtemp(prefix="botson-test-home-")
os.environ.setdefault("BOTSON_HOME", _HOME)
os.environ.pop("BOTSON_CONFIG", None)
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
