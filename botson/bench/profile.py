"""Where the CPU goes in a bench run: py-spy's collapsed stacks summed into the turn's stages.

    py-spy record --threads --format raw -o stacks.txt -- python -m botson.cli.main bench ...
    python -m botson.bench.profile stacks.txt

Samples whose innermost frame is a wait (select, sleep, an idle worker) are
dropped. Each other sample is charged to the first stage whose marker appears in its stack
(innermost frames first), so a sample inside piper counts for the voice even
when asyncio called it.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

STAGE_MARKERS = (
    ("speech-to-text (faster-whisper)", ("faster_whisper", "ctranslate2", "stt.py", "eager.py")),
    ("text-to-speech (piper)", ("piper", "onnxruntime", "tts.py")),
    ("LLM (llama.cpp, embedded)", ("xllamacpp", "embedded.py")),
    ("LLM client (openai SDK, HTTP)", ("openai", "httpx", "httpcore", "remote.py", "h11")),
    ("reference server (same process)", ("reference_server.py", "socketserver", "http/server")),
    ("VAD and endpointer", ("webrtcvad", "vad.py", "endpoint.py", "sources.py")),
    ("simulated body", ("body/",)),
    ("reply parsing (brain)", ("brain/",)),
    ("speaker pacing and voice pipeline", ("speakers.py", "conversation/")),
    ("event loop and other", ("",)),
)
"""(stage, substrings of a frame that mark it), most specific first."""


LOADING = "model loading, warm-up and imports"
LOADING_MARKERS = ("build_robot", "_find_and_load", "warm_up.py", "ensure_bench_utterances")
"""A stack through any of these is start-up cost, not a turn's."""
IDLE_MARKERS = ("select (", "wait (threading.py", "readinto (socket.py", "sleep (", "thread.py:81)",
                "Queue.get (", "_monitor.py")
"""Innermost frames of a thread that is only waiting (py-spy counts some of those as busy under load)."""


def is_idle(stack: str) -> bool:
    """True when the innermost frame of a collapsed stack is a wait, not work."""
    innermost = stack.rsplit(";", 1)[-1]
    return any(marker in innermost for marker in IDLE_MARKERS)


def stage_of(stack: str) -> str:
    """The stage a collapsed stack (frames joined by ';', outermost first) belongs to."""
    if any(marker in stack for marker in LOADING_MARKERS):
        return LOADING
    frames = stack.split(";")[::-1]
    for frame in frames:
        for stage, markers in STAGE_MARKERS[:-1]:
            if any(marker in frame for marker in markers):
                return stage
    return STAGE_MARKERS[-1][0]


def tally(lines: list[str]) -> Counter[str]:
    """Samples per stage from py-spy's raw (collapsed) output: 'frame;frame;... COUNT' lines."""
    counts: Counter[str] = Counter()
    for line in lines:
        stack, _, number = line.rstrip().rpartition(" ")
        if stack and number.isdigit() and not is_idle(stack):
            counts[stage_of(stack)] += int(number)
    return counts


def table(counts: Counter[str], rate_hz: float) -> str:
    """A Markdown table: stage, thread-seconds (samples / rate), share."""
    total = sum(counts.values()) or 1
    rows = ["| stage | thread-s | share |", "|---|---:|---:|"]
    for stage, samples in counts.most_common():
        rows.append(f"| {stage} | {samples / rate_hz:.1f} | {100 * samples / total:.0f}% |")
    rows.append(f"| total | {total / rate_hz:.1f} | 100% |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Print the table for a py-spy raw file."""
    parser = argparse.ArgumentParser(description="CPU per stage from py-spy collapsed stacks")
    parser.add_argument("stacks", type=Path)
    parser.add_argument("--rate", type=float, default=100.0, help="py-spy's sampling rate (default 100 Hz)")
    args = parser.parse_args(argv)
    print(table(tally(args.stacks.read_text().splitlines()), args.rate))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
