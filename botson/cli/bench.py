"""`botson bench`: turn latency of the streaming robot against the paper's sequential loop, on real engines."""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import time
from dataclasses import asdict, replace
from typing import Any

from botson.errors import BotsonError

STAGE_LABELS = (
    ("speech_end_detected", "end of speech detected"),
    ("transcript_ready", "transcript ready"),
    ("first_token", "first LLM token"),
    ("sentiment_known", "sentiment known"),
    ("gesture_start", "gesture started"),
    ("first_audio", "first audio out (v2v)"),
    ("turn_done", "turn done"),
)


class BenchError(BotsonError):
    """The benchmark could not run."""


def register(subparsers: Any) -> None:
    """Add `botson bench`."""
    parser = subparsers.add_parser("bench", help="measure turn latency (streaming vs the paper's loop)")
    parser.add_argument("--turns", type=int, default=8, help="turns per pipeline (default 8)")
    parser.add_argument("--model", choices=("reference", "embedded", "realtime-reference"), default="reference",
                        help="reference: local OpenAI-protocol server with fixed speed; embedded: llama.cpp; "
                             "realtime-reference: local realtime (speech-to-speech) server")
    parser.add_argument("--compare-realtime", action="store_true",
                        help="cascaded (reference chat model) and realtime (reference realtime server) side by side")
    parser.add_argument("--first-audio-ms", type=float, default=300.0,
                        help="reference realtime server's first audio delta after response.create")
    parser.add_argument("--realtime-sentiment", choices=("tool", "prefix"), default="tool",
                        help="how the realtime model gives the sentiment (default tool: a function called first)")
    parser.add_argument("--realtime-style", choices=("tool_first", "tool_alone"), default="tool_first",
                        help="reference realtime model: the function call in the reply's response, or alone")
    parser.add_argument("--profile", help="profile name or path (default: from botson.toml)")
    parser.add_argument("--end-silence-ms", type=int, default=0, help="streaming end silence (default: profile)")
    parser.add_argument("--ttft-ms", type=float, default=250.0, help="reference model's time to first token")
    parser.add_argument("--tokens-per-s", type=float, default=60.0, help="reference model's token rate")
    parser.add_argument("--llm-threads", type=int, default=1,
                        help="embedded model's CPU threads (default 1: fastest on 2 shared cores; 0: brain.threads)")
    parser.add_argument("--no-speculative", action="store_true",
                        help="streaming robot without the speculative reply during the end silence")
    parser.add_argument("--idle-s", type=float, default=10.0, help="seconds of idle-CPU measurement (0: skip)")
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--paper-only", "--paper", dest="paper_only", action="store_true",
                      help="only the paper's sequential pipeline")
    only.add_argument("--streaming-only", action="store_true", help="only the streaming pipeline")
    parser.add_argument("--json", action="store_true", help="print everything as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print the report."""
    if args.turns < 1:
        raise BenchError("--turns must be at least 1")
    if args.compare_realtime or args.model == "realtime-reference":
        report = asyncio.run(_bench_realtime(args))
        print(json.dumps(report, indent=2) if args.json else _format_realtime(report))
        return 0
    report = asyncio.run(_bench(args))
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0


def _pipelines(args: argparse.Namespace) -> tuple[str, ...]:
    """Which pipelines this run measures."""
    if args.paper_only:
        return ("paper",)
    return ("streaming",) if args.streaming_only else ("streaming", "paper")


async def _bench(args: argparse.Namespace) -> dict[str, Any]:
    """Start the reference server if needed, build the robot once, run, report."""
    from botson.bench.reference_server import ReferenceServer
    from botson.bench.runner import cpu_s, peak_memory_mb, ratio

    server = ReferenceServer(args.ttft_ms, args.tokens_per_s).start() if args.model == "reference" else None
    cpu0, wall0, load0 = cpu_s(), time.monotonic(), os.getloadavg()[0]
    try:
        report = await _run_pipelines(args, server.base_url if server else "")
    finally:
        if server:
            server.stop()
    if server:
        report["reference_model"] = {"ttft_ms": args.ttft_ms, "tokens_per_s": args.tokens_per_s}
    report["ratio_voice_to_voice"] = ratio(report)
    report["cpu_s_total"] = round(cpu_s() - cpu0, 2)
    report["wall_s_total"] = round(time.monotonic() - wall0, 2)
    report["peak_memory_mb"] = peak_memory_mb()
    report["machine"] = {"cpus": os.cpu_count(), "load_average_start": round(load0, 2),
                         "load_average_end": round(os.getloadavg()[0], 2)}
    return report


async def _bench_realtime(args: argparse.Namespace) -> dict[str, Any]:
    """The realtime pipeline, and with --compare-realtime the cascaded streaming one before it."""
    from botson.bench.brains import bench_config
    from botson.bench.realtime_bench import run_realtime
    from botson.config import load_config

    report: dict[str, Any] = {}
    wall0, load0 = time.monotonic(), os.getloadavg()[0]
    if args.compare_realtime:
        cascaded_args = argparse.Namespace(**{**vars(args), "model": "reference", "streaming_only": True,
                                              "paper_only": False, "idle_s": 0.0})
        report["cascaded"] = (await _bench(cascaded_args))["streaming"]
    config = load_config(getattr(args, "config", None), {"profile": args.profile} if args.profile else None)
    config = bench_config(config, "embedded")
    if args.end_silence_ms:
        config = replace(config, ears=replace(config.ears, end_silence_ms=args.end_silence_ms))
    report.update(await run_realtime(config, args.turns, args.first_audio_ms, args.realtime_style,
                                     args.realtime_sentiment))
    report["wall_s_total"] = round(time.monotonic() - wall0, 2)
    report["machine"] = {"cpus": os.cpu_count(), "load_average_start": round(load0, 2),
                         "load_average_end": round(os.getloadavg()[0], 2)}
    return report


def _format_realtime(report: dict[str, Any]) -> str:
    """The realtime report (side by side with the cascaded one when it was run)."""
    from botson.bench.realtime_bench import format_comparison

    machine = report["machine"]
    setup = report["setup"]
    head = (f"botson bench: realtime-reference ({report['reference_realtime']}), profile {setup['profile']}, "
            f"end silence {setup['end_silence_ms']} ms")
    body = format_comparison(report.get("cascaded", {}), report["realtime"])
    tail = (f"{machine['cpus']} CPUs, load average {machine['load_average_start']} at start, "
            f"{machine['load_average_end']} at end; {report['wall_s_total']} s")
    return "\n".join([head, "", body, "", *_pipeline_lines("realtime", report["realtime"]), "", tail])


async def _run_pipelines(args: argparse.Namespace, base_url: str) -> dict[str, Any]:
    """Build the robot on the bench config and run the turns."""
    from botson.bench.brains import bench_config, make_bench_brain
    from botson.bench.runner import BenchOptions, describe_setup, run_bench
    from botson.config import load_config
    from botson.conversation import build_robot
    from botson.ears.sources import FakeMic
    from botson.profile import load_profile
    from botson.voice.speakers import RecordingSpeaker

    config = load_config(getattr(args, "config", None), {"profile": args.profile} if args.profile else None)
    config = bench_config(config, args.model, base_url, args.llm_threads)
    if args.end_silence_ms:
        config = replace(config, ears=replace(config.ears, end_silence_ms=args.end_silence_ms))
    if args.no_speculative:
        config = replace(config, ears=replace(config.ears, speculative_reply=False))
    profile = load_profile(config.profile)
    loaded0 = time.monotonic()
    mic = FakeMic(realtime=True)
    robot = build_robot(config, profile, source=mic, speaker=RecordingSpeaker(realtime=True),
                        brain=make_bench_brain(config, profile))
    setup = describe_setup(robot, config, profile, args.model, time.monotonic() - loaded0)
    try:
        report = await run_bench(robot, mic, BenchOptions(args.turns, _pipelines(args), args.idle_s))
    finally:
        await robot.close()
    return {"setup": asdict(setup), **report}


def format_report(report: dict[str, Any]) -> str:
    """The report for a terminal: per-turn rows, then median and p95 per stage."""
    setup = report["setup"]
    lines = [f"botson bench: model {setup['model']}, profile {setup['profile']}, "
             f"end silence {setup['end_silence_ms']} ms, speculative reply "
             f"{'on' if setup.get('speculative_reply') else 'off'}, engines loaded in {setup['load_s']} s",
             "  " + ", ".join(f"{k} {v}" for k, v in setup["engines"].items())]
    for name in ("streaming", "paper"):
        if name in report:
            lines += ["", *_pipeline_lines(name, report[name])]
    lines.append("")
    if report.get("ratio_voice_to_voice"):
        lines.append(f"voice-to-voice, paper / streaming (medians): {report['ratio_voice_to_voice']}x")
    if "idle" in report:
        idle = report["idle"]
        lines.append(f"idle, waiting for the button: {idle['cpu_percent']}% CPU over {idle['seconds']} s")
    machine = report["machine"]
    lines.append(f"CPU {report['cpu_s_total']} s over {report['wall_s_total']} s; "
                 f"peak memory {report['peak_memory_mb']} MB; {machine['cpus']} CPUs, load average "
                 f"{machine['load_average_start']} at start, {machine['load_average_end']} at end")
    return "\n".join(lines)


def _pipeline_lines(name: str, part: dict[str, Any]) -> list[str]:
    """One pipeline's table."""
    keys = [k for k, _ in STAGE_LABELS]
    head = "  turn " + "".join(f"{k[:10]:>11}" for k in keys) + "     cpu  said"
    used = f", speculative reply used {part['speculative_reply_used']}" if "speculative_reply_used" in part else ""
    lines = [f"{name} pipeline (ms after the end of speech; heard {part['heard']}, "
             f"gesture no later than voice {part['gesture_not_after_voice']}{used})", head]
    for turn in part["turns"]:
        t = turn["timings_ms"]
        cells = "".join(f"{t[k]:>11.0f}" if k in t else f"{'-':>11}" for k in keys)
        lines.append(f"  {turn['turn'] % 1000:>4} {cells} {turn['cpu_ms']:>7.0f}  {turn['said'][:32]}")
    summary = part["summary"]
    for stat in ("median", "p95"):
        cells = "".join(f"{summary[k][stat]:>11.0f}" if k in summary else f"{'-':>11}" for k in keys)
        lines.append(f"  {stat:>4} {cells}")
    return lines
