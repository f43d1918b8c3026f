"""`botson bench --compare-realtime`: the cascaded pipeline and the realtime one, side by side, on the reference servers.

Both run the same recorded utterances through the same ears (real VAD and
Whisper), the same simulated body and a real-time recording speaker. The
cascaded robot talks to the reference chat model; the realtime robot to the
reference realtime server (Whisper hears, piper speaks, first audio
first_audio_ms after response.create, audio at 2x real time). Every number is
read from the robots' events.
"""

from __future__ import annotations

import os
import time
from dataclasses import asdict, replace
from typing import Any

from botson.config import Config

REALTIME_KEY_ENV = "BOTSON_REFERENCE_API_KEY"
COMPARED = (
    ("speech_end_detected", "end of speech detected"),
    ("transcript_ready", "transcript ready"),
    ("sentiment_known", "sentiment known"),
    ("gesture_start", "gesture started"),
    ("server_first_audio", "server's first audio delta"),
    ("first_audio", "first audio out (v2v)"),
    ("own_overhead", "Botson's overhead (delta -> speaker)"),
    ("turn_done", "turn done"),
)


def realtime_config(base: Config, base_url: str, sentiment: str) -> Config:
    """The bench config pointed at the reference realtime server (no fallback: a failure shows as a failure).

    Botson's own eager transcription is off: the server transcribes, and both on one 2-core machine would
    measure this machine, not the pipeline (Botson's recogniser still runs when the server's words are missing)."""
    os.environ.setdefault(REALTIME_KEY_ENV, "reference")
    brain = replace(base.brain, model="realtime:gpt-realtime", base_url=base_url, api_key_env=REALTIME_KEY_ENV,
                    fallback=(), realtime_sentiment=sentiment)  # type: ignore[arg-type]
    return replace(base, brain=brain, body=replace(base.body, uri="sim://"),
                   ears=replace(base.ears, speculative_reply=False, eager_transcribe=False))


async def run_realtime(config: Config, turns: int, first_audio_ms: float, style: str, sentiment: str) -> dict[str, Any]:
    """The realtime pipeline's turns against a fresh reference realtime server."""
    from botson.bench.realtime_server import RealtimeReferenceServer
    from botson.bench.runner import BenchOptions, describe_setup, run_bench
    from botson.bench.utterances import BENCH_UTTERANCES
    from botson.conversation import build_robot
    from botson.ears.sources import FakeMic
    from botson.profile import load_profile
    from botson.voice.speakers import RecordingSpeaker

    with RealtimeReferenceServer(first_audio_ms=first_audio_ms, sentiment_style=style,
                                 script=BENCH_UTTERANCES) as server:
        config = realtime_config(config, server.base_url, sentiment)
        profile = load_profile(config.profile)
        loaded0 = time.monotonic()
        mic = FakeMic(realtime=True)
        robot = build_robot(config, profile, source=mic, speaker=RecordingSpeaker(realtime=True))
        setup = describe_setup(robot, config, profile, "realtime-reference", time.monotonic() - loaded0)
        try:
            report = await run_bench(robot, mic, BenchOptions(turns, ("streaming",), 0.0))
        finally:
            await robot.close()
    part = report.pop("streaming")
    errors = sum(1 for t in part["turns"] if not t["reply"])
    return {"setup": asdict(setup), "realtime": part, "failed_turns": errors,
            "reference_realtime": {"first_audio_ms": first_audio_ms, "speed": 2.0, "sentiment_style": style,
                                   "sentiment": sentiment}}


def format_comparison(cascaded: dict[str, Any], realtime: dict[str, Any]) -> str:
    """Medians (and p95) of both pipelines, stage by stage, in ms after the end of the person's speech."""
    c, r = cascaded.get("summary", {}), realtime.get("summary", {})
    lines = ["cascaded (ears -> reference chat model -> piper) against realtime (reference realtime server), "
             "ms after the end of speech, median / p95",
             f"  {'stage':<40}{'cascaded':>18}{'realtime':>18}"]
    for key, label in COMPARED:
        lines.append(f"  {label:<40}{_cell(c, key):>18}{_cell(r, key):>18}")
    lines.append(f"  {'gesture no later than voice':<40}{cascaded.get('gesture_not_after_voice', '-'):>18}"
                 f"{realtime.get('gesture_not_after_voice', '-'):>18}")
    lines.append(f"  {'turns heard':<40}{cascaded.get('heard', '-'):>18}{realtime.get('heard', '-'):>18}")
    return "\n".join(lines)


def _cell(summary: dict[str, Any], key: str) -> str:
    """'median / p95' or '-'."""
    if key not in summary:
        return "-"
    return f"{summary[key]['median']:.0f} / {summary[key]['p95']:.0f}"
