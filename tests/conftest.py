"""Suite-wide setup: Botson's data folder points at a temporary directory, never at ~.

Ctrl-C is restored when the suite was started in the background by a
non-interactive shell (which ignores SIGINT, and an ignored signal is
inherited through exec): the CLI tests stop `botson sim` and friends with
SIGINT, as a user's Ctrl-C would.
"""

import os
import signal
import tempfile

_HOME = tempfile.mkdtemp(prefix="botson-test-home-")
os.environ.setdefault("BOTSON_HOME", _HOME)
os.environ.pop("BOTSON_CONFIG", None)
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
