"""A safe stop on SIGTERM: the command's main task is cancelled, so every cleanup runs, within a hard deadline.

`systemctl stop`, `docker stop` and a lab's fleet scripts send SIGTERM; by
default Python dies on it at once, leaving servos wherever they were, the
serial port open and the turn in progress unrecorded. Here SIGTERM cancels the
main task (as Ctrl-C does): the robot closes (servos to rest, port closed), the
recorder keeps the unfinished turn as interrupted, and the command exits 0.
If cleanup hangs, the process exits anyway STOP_DEADLINE_S after the signal
(SQLite in WAL mode keeps every committed turn either way).
"""

from __future__ import annotations

import asyncio
import os
import signal
import sys
import threading
from collections.abc import Coroutine
from typing import Any, TypeVar

T = TypeVar("T")
STOP_DEADLINE_S = 1.8
"""Longest cleanup after SIGTERM before a hard exit, seconds (the promise is a clean exit within 2 s)."""
EXIT_FORCED = 143
"""Exit status when cleanup overran the deadline (128 + SIGTERM, as the default action gives)."""


class Stopped(Exception):  # noqa: N818 - a fact, like KeyboardInterrupt
    """The command was stopped by SIGTERM and cleaned up."""


def run_stoppable(main: Coroutine[Any, Any, T]) -> T:
    """asyncio.run(main), with SIGTERM cancelling it cleanly (raises Stopped once the cleanup is done)."""
    return asyncio.run(_guarded(main))


async def _guarded(main: Coroutine[Any, Any, T]) -> T:
    """Run main as this task; SIGTERM cancels it; a cancellation we caused becomes Stopped."""
    loop = asyncio.get_running_loop()
    task = asyncio.current_task()
    assert task is not None
    stopping = threading.Event()
    loop.add_signal_handler(signal.SIGTERM, _stop, task, stopping)
    try:
        return await main
    except asyncio.CancelledError:
        if stopping.is_set():
            raise Stopped from None
        raise
    finally:
        loop.remove_signal_handler(signal.SIGTERM)


def _stop(task: asyncio.Task[Any], stopping: threading.Event) -> None:
    """First SIGTERM: cancel the main task and arm the hard deadline; a second one is ignored."""
    if stopping.is_set():
        return
    stopping.set()
    print("botson: stopping (SIGTERM)", file=sys.stderr, flush=True)
    deadline = threading.Timer(STOP_DEADLINE_S, _force_exit)
    deadline.daemon = True
    deadline.start()
    task.cancel()


def _force_exit() -> None:
    """Cleanup overran the deadline: leave now."""
    print(f"botson: cleanup took over {STOP_DEADLINE_S:g} s; exiting", file=sys.stderr, flush=True)
    os._exit(EXIT_FORCED)
