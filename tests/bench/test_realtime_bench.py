"""The realtime side of `botson bench`: its config and the side-by-side table."""

from __future__ import annotations

import pytest

from botson.bench.realtime_bench import format_comparison, realtime_config
from botson.bench.realtime_server import RealtimeReferenceServer
from botson.brain.factory import make_brain, realtime_settings
from botson.config import Config
from botson.profile import load_profile


def _part(first_audio: float, overhead: float | None) -> dict:
    """A pipeline report with a few medians."""
    summary = {"first_audio": {"median": first_audio, "p95": first_audio + 50, "n": 3},
               "gesture_start": {"median": first_audio - 100, "p95": first_audio, "n": 3}}
    if overhead is not None:
        summary["own_overhead"] = {"median": overhead, "p95": overhead + 2, "n": 3}
    return {"summary": summary, "gesture_not_after_voice": "3/3", "heard": "3/3"}


def test_comparison_table_shows_both_pipelines_stage_by_stage():
    """Each stage a row, cascaded then realtime; a stage one pipeline lacks shows '-'."""
    table = format_comparison(_part(1200, None), _part(1100, 4))
    row = next(line for line in table.splitlines() if "first audio out" in line)
    assert "1200 / 1250" in row and "1100 / 1150" in row
    overhead = next(line for line in table.splitlines() if "overhead" in line)
    assert overhead.split()[-4:] == ["-", "4", "/", "6"]


def test_realtime_config_points_at_the_reference_server_without_fallback():
    """The realtime bench robot talks to the given server, has no cascaded fallback, never speculates."""
    config = realtime_config(Config(), "http://127.0.0.1:9/v1", "prefix")
    settings = realtime_settings(config)
    assert settings is not None and settings.base_url == "http://127.0.0.1:9/v1" and settings.sentiment == "prefix"
    assert make_brain(config, load_profile("botson")).backends == []
    assert not config.ears.speculative_reply


def test_reference_server_refuses_an_unknown_fault():
    """A misbehaviour it does not know is named with the allowed ones."""
    with pytest.raises(ValueError, match="drop"):
        RealtimeReferenceServer(fault="explode")
