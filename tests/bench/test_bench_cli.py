"""`botson bench` end to end on the real engines (VAD, whisper, reference model, piper, sim body)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any

import pytest

from botson.bench.runner import STAGES

pytestmark = pytest.mark.slow
EXPECTED_STAGES = set(STAGES) | {"gesture_lead"}


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """One two-turn run of both pipelines, as JSON (recordings cached in a temporary BOTSON_HOME)."""
    env = {**os.environ, "BOTSON_HOME": os.environ.get("BOTSON_HOME") or str(tmp_path_factory.mktemp("home"))}
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "bench", "--turns", "2", "--json",
                           "--idle-s", "1"], capture_output=True, text=True, timeout=280, env=env,
                          check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


def test_report_has_every_top_level_key(report: dict[str, Any]) -> None:
    assert {"setup", "streaming", "paper", "ratio_voice_to_voice", "cpu_s_total", "peak_memory_mb",
            "idle", "machine", "reference_model"} <= set(report)
    assert report["peak_memory_mb"] > 0
    assert 0 <= report["idle"]["cpu_percent"] <= 100


def test_streaming_turns_have_every_stage(report: dict[str, Any]) -> None:
    streaming = report["streaming"]
    assert streaming["heard"] == "2/2"
    for turn in streaming["turns"]:
        assert set(turn["timings_ms"]) == EXPECTED_STAGES
        assert turn["transcript"] and turn["reply"] and turn["cpu_ms"] > 0
    assert {"median", "p95", "n"} <= set(streaming["summary"]["first_audio"])


def test_paper_pipeline_produces_the_same_kinds_of_timings(report: dict[str, Any]) -> None:
    paper = report["paper"]
    assert paper["heard"] == "2/2"
    assert set(paper["summary"]) == set(report["streaming"]["summary"])
    for turn in paper["turns"]:
        timings = turn["timings_ms"]
        assert timings["speech_end_detected"] >= 900, "the paper waits for a second of silence"
        assert timings["sentiment_known"] <= timings["first_audio"] <= timings["gesture_start"], \
            "sequential: the whole reply, then the voice, then the gesture"
    assert report["ratio_voice_to_voice"] is not None


def test_stage_order_holds_in_the_streaming_pipeline(report: dict[str, Any]) -> None:
    for turn in report["streaming"]["turns"]:
        t = turn["timings_ms"]
        # A speculative reply's transcript and first token may come before the end is detected ...
        assert t["transcript_ready"] <= t["first_token"] <= t["sentiment_known"] <= t["gesture_start"]
        # ... but what the person sees and hears never does.
        assert t["speech_end_detected"] <= t["gesture_start"] and t["speech_end_detected"] <= t["first_audio"]
        assert t["first_audio"] <= t["turn_done"]
        if turn["speculation"] != "used":
            assert t["speech_end_detected"] <= t["transcript_ready"]
