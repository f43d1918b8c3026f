"""`botson sim` as a user starts it: prints the page's address, serves the robot, stops on Ctrl-C."""

from __future__ import annotations

import os
import queue
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import httpx

START_TIMEOUT_S = 90.0
"""Loading the embedded models on a busy 2-core machine takes a few seconds; allow plenty."""


def read_lines(stream: object, lines: queue.Queue[str]) -> None:
    """Copy a process's output into a queue, line by line."""
    for line in stream:  # type: ignore[attr-defined]
        lines.put(line)


def test_botson_sim_serves_the_page_and_prints_its_address(tmp_path: Path) -> None:
    env = {**os.environ, "BOTSON_HOME": str(tmp_path)}
    process = subprocess.Popen(
        [sys.executable, "-m", "botson.cli.main", "sim", "--no-open", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, cwd=tmp_path)
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=read_lines, args=(process.stdout, lines), daemon=True).start()
    try:
        url, seen = None, []
        while url is None:
            line = lines.get(timeout=START_TIMEOUT_S)
            seen.append(line)
            found = re.search(r"the page is at (http://127\.0\.0\.1:\d+/)", line)
            url = found[1] if found else None
        info = httpx.get(f"{url}api/info", timeout=10).json()
        assert info["body"] == "sim" and info["profile"] == "botson"
        assert "<svg" in httpx.get(url, timeout=10).text
    finally:
        process.send_signal(signal.SIGINT)
        try:
            code = process.wait(30)
        except subprocess.TimeoutExpired:
            process.kill()  # never leave a robot running after the test
            process.wait()
            raise
    assert code in (0, 130), "".join(seen)
