"""Suite-wide setup: Botson's data folder points at a temporary directory, never at ~."""

import os
import tempfile

_HOME = tempfile.mkdtemp(prefix="botson-test-home-")
os.environ.setdefault("BOTSON_HOME", _HOME)
os.environ.pop("BOTSON_CONFIG", None)
