"""Where this process's resident memory is: by mapping (/proc/self/smaps) and inside glibc's malloc.

A soak that grows needs to say what grew: the malloc heap and its thread
arenas (anonymous mappings), a native library's own code and data, thread
stacks, or memory malloc holds free but has not given back (mallinfo2's
`fordblks`: what `malloc_trim` could return).
"""

from __future__ import annotations

import asyncio
import ctypes
import functools
import os
import re
import time
from collections import deque
from pathlib import Path
from typing import Any

from botson.events import Event, TurnDone

SMAPS = Path("/proc/self/smaps")
M_ARENA_MAX = -8
"""mallopt's parameter number for the most malloc arenas (glibc's malloc.h)."""
MALLOC_ARENAS = 2
"""Arenas the robot's malloc may use: glibc's default (8 per core) lets each worker thread of whisper, piper and
llama.cpp keep its own fragmented arena; 2 took the embedded bench's peak from 655-692 to 585-614 MB with no
slower first audio (`MALLOC_ARENA_MAX=2 botson bench --model embedded --streaming-only`, docs/latency.md)."""
TRIM_TIMES_KEPT = 50
"""How many trim durations TrimAfterTurn keeps."""
_HEADER = re.compile(r"^[0-9a-f]+-[0-9a-f]+ \S+ \S+ \S+ \S+\s*(.*)$")


def _kind(name: str) -> str:
    """The group a mapping's name belongs to: heap, anon, stack, a library's file name, or other."""
    if name == "[heap]":
        return "heap"
    if not name:
        return "anon"
    if name.startswith("[stack"):
        return "stack"
    if name.startswith("["):
        return "other"
    base = name.rsplit("/", 1)[-1]
    return base.split(".so")[0] + ".so" if ".so" in base else "files"


def rss_by_mapping_mb(text: str | None = None, top: int = 8) -> dict[str, float]:
    """Resident MB by mapping group, the `top` largest plus `rest`; from /proc/self/smaps (or its `text`)."""
    if text is None:
        try:
            text = SMAPS.read_text()
        except OSError:
            return {}
    kb: dict[str, int] = {}
    kind = "other"
    for line in text.splitlines():
        header = _HEADER.match(line)
        if header:
            kind = _kind(header.group(1).strip())
        elif line.startswith("Rss:"):
            kb[kind] = kb.get(kind, 0) + int(line.split()[1])
    ranked = sorted(kb.items(), key=lambda item: -item[1])
    groups = {name: round(size / 1024, 1) for name, size in ranked[:top]}
    rest = sum(size for _, size in ranked[top:])
    if rest:
        groups["rest"] = round(rest / 1024, 1)
    return groups


class _MallInfo2(ctypes.Structure):
    """glibc's struct mallinfo2 (2.33+): sizes in bytes as size_t."""

    _fields_ = [(name, ctypes.c_size_t) for name in
                ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks",
                 "keepcost")]


@functools.cache
def _libc() -> ctypes.CDLL | None:
    """glibc 2.33+ (mallinfo2 and malloc_trim), or None on another C library (musl, macOS)."""
    try:
        libc = ctypes.CDLL("libc.so.6")  # glibc's soname: find_library would run ldconfig at every start
    except OSError:
        return None
    if not (hasattr(libc, "mallinfo2") and hasattr(libc, "malloc_trim")):
        return None
    libc.mallinfo2.restype = _MallInfo2
    libc.malloc_trim.argtypes, libc.malloc_trim.restype = [ctypes.c_size_t], ctypes.c_int
    libc.mallopt.argtypes, libc.mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return libc


def malloc_mb() -> dict[str, float]:
    """glibc malloc, all arenas: MB in use, MB free but kept, MB in mmapped blocks ({} off glibc)."""
    libc = _libc()
    if libc is None:
        return {}
    info = libc.mallinfo2()
    mb = 1024 * 1024
    return {"in_use_mb": round(info.uordblks / mb, 1), "free_kept_mb": round(info.fordblks / mb, 1),
            "mmapped_mb": round(info.hblkhd / mb, 1)}


def limit_malloc_arenas(count: int = MALLOC_ARENAS) -> bool:
    """Cap glibc's malloc arenas (before worker threads start); False off glibc or when MALLOC_ARENA_MAX is set."""
    libc = _libc()
    if libc is None or os.environ.get("MALLOC_ARENA_MAX"):
        return False
    return bool(libc.mallopt(M_ARENA_MAX, count))


def trim_malloc() -> bool:
    """Give malloc's free pages back to the OS (`malloc_trim(0)`, every arena); False when nothing was returned."""
    libc = _libc()
    return bool(libc.malloc_trim(0)) if libc is not None else False


class TrimAfterTurn:
    """Gives malloc's free pages back after each turn, in a worker thread, one trim at a time.

    whisper, piper and the maths libraries allocate and free hundreds of MB a
    turn on worker threads; glibc keeps what they freed in its thread arenas,
    fragmented, so the process grew 50-130 MB over a 10-minute hands-free soak
    with the memory in use flat (mallinfo2). A bus listener: call see() with
    every event."""

    def __init__(self) -> None:
        self._running: asyncio.Future[float] | None = None
        self.trims_ms: deque[float] = deque(maxlen=TRIM_TIMES_KEPT)
        """How long the latest trims took, milliseconds (the soak reports them)."""
        self.count = 0
        """Trims done so far."""

    def see(self, event: Event) -> None:
        """On TurnDone, start a trim unless one is still running (or there is no event loop)."""
        if not isinstance(event, TurnDone) or (self._running is not None and not self._running.done()):
            return
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            return
        self._running = loop.run_in_executor(None, self._timed_trim)

    async def settled(self) -> None:
        """Wait for the trim in progress, if any (a soak samples memory between turns, trimmed)."""
        if self._running is not None:
            await asyncio.shield(self._running)

    def _timed_trim(self) -> float:
        """One trim; its duration in ms, kept."""
        start_s = time.perf_counter()
        trim_malloc()
        took_ms = (time.perf_counter() - start_s) * 1000
        self.trims_ms.append(took_ms)
        self.count += 1
        return took_ms


def memory_snapshot() -> dict[str, dict[str, float]]:
    """Resident MB by mapping and malloc's MB in use / kept free: what a soak reports after warm-up and at the end."""
    return {"rss_by_mapping_mb": rss_by_mapping_mb(top=12), "malloc_mb": malloc_mb()}


def where_memory_went(after_warmup: dict[str, Any], end: dict[str, Any], trimmer: TrimAfterTurn) -> dict[str, Any]:
    """A soak's memory section: the two snapshots, each mapping group's growth, and how long the trims took."""
    before, after = after_warmup.get("rss_by_mapping_mb", {}), end.get("rss_by_mapping_mb", {})
    growth = {name: round(after.get(name, 0.0) - before.get(name, 0.0), 1) for name in {*before, *after}}
    ranked = dict(sorted(growth.items(), key=lambda item: -abs(item[1]))[:6])
    trims, trim_count = sorted(trimmer.trims_ms), trimmer.count
    return {"after_warmup": after_warmup, "end": end, "rss_growth_by_mapping_mb": ranked,
            "malloc_trims": trim_count,
            "malloc_trim_ms_median": round(trims[len(trims) // 2], 1) if trims else None,
            "malloc_trim_ms_max": round(trims[-1], 1) if trims else None}
