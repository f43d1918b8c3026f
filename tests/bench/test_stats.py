"""Median and p95 of stage timings, and stage timings read from events."""

from __future__ import annotations

from botson.bench.runner import EventLog, ratio
from botson.bench.stats import p95, summarize
from botson.events import AudioStarted, GestureStarted, SpeechEnded, Transcript


def test_p95_is_the_nearest_rank() -> None:
    assert p95([3.0, 1.0, 2.0]) == 3.0
    assert p95(list(map(float, range(1, 101)))) == 95.0


def test_summary_counts_each_stage_where_present() -> None:
    summary = summarize([{"a": 1.0, "b": 10.0}, {"a": 3.0}])
    assert summary["a"] == {"median": 2.0, "p95": 3.0, "n": 2}
    assert summary["b"]["n"] == 1


def test_event_log_times_stages_from_the_end_of_speech() -> None:
    log = EventLog()
    for event in (SpeechEnded(turn=1, at_ms=1500.0, speech_end_at_ms=1000.0), Transcript(turn=1, at_ms=1600.0),
                  GestureStarted(turn=1, at_ms=1900.0), AudioStarted(turn=1, at_ms=2000.0),
                  AudioStarted(turn=1, at_ms=2500.0), Transcript(turn=2, at_ms=9000.0)):
        log.see(event)
    timings = log.timings_ms(1)
    assert timings == {"speech_end_detected": 500.0, "transcript_ready": 600.0, "gesture_start": 900.0,
                       "first_audio": 1000.0, "gesture_lead": 100.0}
    assert log.timings_ms(3) == {}


def test_ratio_of_voice_to_voice_medians() -> None:
    report = {"paper": {"summary": {"first_audio": {"median": 4000.0}}},
              "streaming": {"summary": {"first_audio": {"median": 1000.0}}}}
    assert ratio(report) == 4.0
    assert ratio({"streaming": report["streaming"]}) is None


def test_engine_meter_times_calls_under_the_pipeline_label() -> None:
    from botson.bench.meter import EngineMeter

    meter = EngineMeter()
    meter.label = "paper"
    assert meter.timed("tts", sum, [1, 2, 3]) == 6
    meter.timed("tts", sum, [4])
    report = meter.report()
    assert set(report) == {"paper.tts"} and report["paper.tts"]["calls"] == 2
    assert report["paper.tts"]["median_cpu_ms"] >= 0
