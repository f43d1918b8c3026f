"""A freed in-process model goes to the reaper thread: its destructor can never block the caller or the exit."""

from __future__ import annotations

import subprocess
import sys
import threading

from botson.brain.embedded import release_server


class _SlowToFree:
    """Stands in for an xllamacpp Server whose destructor waits (for its start-up thread, in the real one)."""

    def __init__(self, gate: threading.Event, freed_on: list[str]) -> None:
        self.gate, self.freed_on = gate, freed_on

    def __del__(self) -> None:
        self.gate.wait(30)
        self.freed_on.append(threading.current_thread().name)


def test_a_blocking_destructor_runs_on_the_reaper_not_the_caller():
    """release_server returns while the destructor still waits; the destructor then runs on the reaper thread."""
    gate, freed_on = threading.Event(), []
    holder = [_SlowToFree(gate, freed_on)]
    released = release_server(holder)
    assert holder == [] and not released.is_set()  # the caller is back; the object is not freed yet
    gate.set()
    assert released.wait(30)
    assert freed_on == ["llama-reaper"]


def test_models_left_loaded_at_exit_are_freed_on_the_reaper_and_the_process_exits():
    """The shared in-process model, closed, dropped and left in a cycle: a fresh interpreter must still exit."""
    code = ("from botson.brain.embedded import EmbeddedBackend\n"
            "EmbeddedBackend().close()\n"
            "EmbeddedBackend()\n"
            "kept = [EmbeddedBackend(context_tokens=1024)]\n"  # a second shared server, never closed
            "kept.append(kept)\n"  # in a cycle, so only the shutdown's garbage collection frees it
            "print('exited cleanly')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "exited cleanly" in done.stdout
