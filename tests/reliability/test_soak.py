"""A short soak (CI's): scripted turns with faults at 30%, every one answered, the report complete."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from botson.reliability.soak import run_soak

ROOT = Path(__file__).resolve().parents[2]
FIELDS = ("turns", "failed_turns", "rss_mb_after_warmup", "rss_mb_end", "open_fds_start", "open_fds_end",
          "threads_start", "threads_end", "first_audio_ms_first_tenth", "first_audio_ms_last_tenth")


async def test_a_short_soak_with_faults_answers_every_turn(tmp_path: Path) -> None:
    report = await run_soak(12, fault_rate=0.3, seed=3, voice="espeak", folder=tmp_path)
    assert set(FIELDS) <= set(report)
    assert report["turns"] == 12 and report["failed_turns"] == 0
    assert sum(report["faults_injected"].values()) > 0  # faults were met, and survived
    for tenth in ("first_audio_ms_first_tenth", "first_audio_ms_last_tenth"):
        assert report[tenth]["median"] is not None and report[tenth]["p95"] >= report[tenth]["median"]
    assert report["open_fds_end"] > 0 and report["threads_end"] > 0
    memory = report["memory"]  # where the memory is, for a lab whose soak grows
    assert memory["malloc_trims"] >= 1 and memory["malloc_trim_ms_max"] >= memory["malloc_trim_ms_median"]
    for moment in ("after_warmup", "end"):
        assert memory[moment]["malloc_mb"]["in_use_mb"] > 0 and {"heap", "anon"} & set(memory[moment]["rss_by_mapping_mb"])


def test_soak_refuses_a_rate_outside_0_to_1() -> None:
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "soak", "--faults", "10"],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode != 0 and "--faults 10.0: allowed values are from 0 to 1" in done.stderr
    assert "Traceback" not in done.stderr


def test_soak_json_is_one_object(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "soak", "--turns", "2", "--voice", "espeak",
                           "--out", str(tmp_path), "--json"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["turns"] == 2
