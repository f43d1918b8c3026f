"""Time piper per onnxruntime thread setting, idle or beside CPU hogs: how voice.threads was chosen.

    python -m botson.voice.bench_threads --runs 7 --hogs 0
    python -m botson.voice.bench_threads --runs 7 --hogs 2 --json

Each setting loads its own voice; the settings take turns sentence by
sentence (round-robin), so a change in the machine's load hits them all
alike. The hogs are `yes > /dev/null` processes this script starts and ends.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from botson.voice.tts import PiperTTS

SENTENCES = (
    "Hello there, it is nice to meet you.",
    "I am Botson, a small robot who likes to talk with people about their day.",
    "That sounds wonderful, tell me more about it.",
    "I am sorry to hear that, it must have been a hard week for you and your family.",
)
"""Reply-like sentences, short to long (about 1 to 5 s of speech)."""

SETTINGS = ((0, True), (1, False), (2, False), (2, True))
"""(threads, spinning): onnxruntime's default, 1 thread, 2 threads without and with spin-wait."""


@dataclass(frozen=True)
class Result:
    """One setting's timings over every run of every sentence."""

    threads: int
    spinning: bool
    synth_ms: dict[str, list[float]]
    """Wall time of each run, by sentence."""

    def medians_ms(self) -> dict[str, float]:
        """The median synthesis time per sentence."""
        return {text: statistics.median(times) for text, times in self.synth_ms.items()}

    def label(self) -> str:
        """How the setting reads in the table."""
        return "default (0)" if self.threads == 0 else f"{self.threads} thread(s), spin {'on' if self.spinning else 'off'}"


@contextmanager
def cpu_hogs(count: int) -> Iterator[None]:
    """`count` busy processes (`yes > /dev/null`) for the duration; each ended by its own pid."""
    hogs = [subprocess.Popen(["yes"], stdout=subprocess.DEVNULL) for _ in range(count)]
    try:
        time.sleep(0.5 if hogs else 0.0)
        yield
    finally:
        for hog in hogs:
            hog.terminate()
            hog.wait(timeout=5)


def time_once_ms(tts: PiperTTS, text: str) -> float:
    """Wall time of one synthesis, milliseconds."""
    start = time.perf_counter()
    tts.synthesize(text)
    return (time.perf_counter() - start) * 1000


def measure(runs: int, hogs: int) -> tuple[list[Result], dict[str, float]]:
    """Every setting's timings (round-robin) and each sentence's audio length in ms."""
    voices = [PiperTTS(threads=t, spinning=s) for t, s in SETTINGS]
    audio_ms = {text: voices[0].synthesize(text).duration_ms for text in SENTENCES}
    for voice in voices:
        voice.synthesize(SENTENCES[0])  # warm-up
    times: list[dict[str, list[float]]] = [{text: [] for text in SENTENCES} for _ in SETTINGS]
    with cpu_hogs(hogs):
        for _ in range(runs):
            for text in SENTENCES:
                for index, voice in enumerate(voices):
                    times[index][text].append(time_once_ms(voice, text))
    results = [Result(t, s, times[i]) for i, (t, s) in enumerate(SETTINGS)]
    return results, audio_ms


def report(results: list[Result], audio_ms: dict[str, float], hogs: int) -> str:
    """A Markdown table: median ms per sentence (by its audio length) for every setting."""
    load = os.getloadavg()[0]
    header = "| setting | " + " | ".join(f"{audio_ms[t] / 1000:.1f} s" for t in SENTENCES) + " |"
    lines = [f"piper, {hogs} CPU hog(s), {os.cpu_count()} cores, load {load:.2f}", header,
             "|---|" + "---:|" * len(SENTENCES)]
    for result in results:
        medians = result.medians_ms()
        lines.append(f"| {result.label()} | " + " | ".join(f"{medians[t]:.0f}" for t in SENTENCES) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the measurement and print the table (or JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="runs per sentence and setting")
    parser.add_argument("--hogs", type=int, default=0, help="busy `yes` processes beside piper")
    parser.add_argument("--json", action="store_true", help="print every timing as JSON")
    args = parser.parse_args(argv)
    results, audio_ms = measure(args.runs, args.hogs)
    if args.json:
        rows = [{"threads": r.threads, "spinning": r.spinning, "median_ms": r.medians_ms(), "synth_ms": r.synth_ms}
                for r in results]
        print(json.dumps({"hogs": args.hogs, "load_average_1m": os.getloadavg()[0], "audio_ms": audio_ms, "settings": rows}))
    else:
        print(report(results, audio_ms, args.hogs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
