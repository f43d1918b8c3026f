"""Where the process's memory is (smaps by mapping, malloc's in use / kept free), and the trim that gives it back."""

from __future__ import annotations

import ctypes

from botson.process_memory import malloc_mb, rss_by_mapping_mb, trim_malloc
from botson.reliability.soak import process_stats

SMAPS = """\
55d0c0a00000-55d0c8a00000 rw-p 00000000 00:00 0                          [heap]
Size:             131072 kB
Rss:              102400 kB
7f1a00000000-7f1a04000000 rw-p 00000000 00:00 0
Size:              65536 kB
Rss:               51200 kB
7f1a10000000-7f1a12000000 r-xp 00000000 08:01 1234                       /venv/lib/libctranslate2-43588c49.so.4.5.0
Rss:               27648 kB
7f1a20000000-7f1a20400000 r--p 00000000 08:01 99                         /venv/onnxruntime/capi/onnxruntime_pybind11_state.cpython-311-x86_64-linux-gnu.so
Rss:               10240 kB
7f1a30000000-7f1a30100000 r--p 00000000 08:01 77                         /home/x/.cache/botson/ggml-small.bin
Rss:                1024 kB
7ffd00000000-7ffd00021000 rw-p 00000000 00:00 0                          [stack]
Rss:                 132 kB
"""
BLOCK_BYTES = 64 * 1024
"""Under glibc's mmap threshold: these blocks come from the heap, as the engines' buffers did."""


def test_resident_memory_is_grouped_by_mapping() -> None:
    groups = rss_by_mapping_mb(SMAPS, top=4)
    assert groups == {"heap": 100.0, "anon": 50.0, "libctranslate2-43588c49.so": 27.0,
                      "onnxruntime_pybind11_state.cpython-311-x86_64-linux-gnu.so": 10.0, "rest": 1.1}
    assert sum(rss_by_mapping_mb().values()) > 10  # this process, read from /proc/self/smaps


def test_memory_malloc_keeps_after_a_fragmenting_free_goes_back_with_the_trim() -> None:
    libc = ctypes.CDLL("libc.so.6")
    libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]
    blocks = [libc.malloc(BLOCK_BYTES) for _ in range(2000)]  # 125 MB
    for block in blocks:
        ctypes.memset(block, 1, BLOCK_BYTES)  # resident
    for index, block in enumerate(blocks):
        if index % 10:
            libc.free(block)  # 90% freed, every tenth kept: the heap cannot simply shrink from its top
    kept = malloc_mb()
    before_mb = process_stats()["rss_mb"]
    trim_malloc()
    after_mb = process_stats()["rss_mb"]
    for block in blocks[::10]:
        libc.free(block)
    assert kept["free_kept_mb"] >= 100  # freed, yet still the process's
    assert before_mb - after_mb >= 60  # given back (112 MB were free)



ARENA_SCRIPT = """
import ctypes, sys, threading
from botson.process_memory import limit_malloc_arenas
print(limit_malloc_arenas(2) if sys.argv[1] == "limit" else "default")
libc = ctypes.CDLL("libc.so.6")
libc.malloc.restype = ctypes.c_void_p
barrier = threading.Barrier(6)
def work():
    libc.malloc(4096)
    barrier.wait()
threads = [threading.Thread(target=work) for _ in range(5)]
[t.start() for t in threads]
barrier.wait()
[t.join() for t in threads]
libc.malloc_stats()
"""


def _arenas(mode: str, env: dict[str, str] | None = None) -> tuple[str, int]:
    """What limit_malloc_arenas said, and how many arenas glibc's malloc_stats lists after 5 live threads."""
    import os
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", ARENA_SCRIPT, mode], capture_output=True, text=True, timeout=60,
                          env={**os.environ, **(env or {})}, check=True)
    return done.stdout.strip(), done.stderr.count("Arena ")


def test_the_robot_caps_malloc_arenas_unless_the_environment_sets_them() -> None:
    _, default_arenas = _arenas("default")
    assert default_arenas >= 3  # glibc gives concurrent threads their own arenas
    assert _arenas("limit") == ("True", 2)
    said, arenas = _arenas("limit", {"MALLOC_ARENA_MAX": "3"})
    assert said == "False" and arenas == 3  # the person's own setting wins
