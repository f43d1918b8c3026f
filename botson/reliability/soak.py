"""`botson soak`: many scripted turns through the whole robot, with faults at a rate; what leaks, what slows.

Turns are typed (or spoken into the fake mic with audio=True) and cycle
through the benchmark's eight utterances, ten turns a conversation. The model
is the loopback reference model, misbehaving at the given rate (every fault of
botson.reliability.faults), with a healthy reference model as fallback; the
voice (a real engine) fails on that share of sentences too. A turn fails when
the person heard nothing at all. Memory, descriptors and threads are read from
/proc after warm-up and at the end.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from botson.bench.utterances import BENCH_UTTERANCES, ensure_bench_utterances, load_utterance
from botson.process_memory import memory_snapshot, where_memory_went
from botson.reliability.faults import FaultServer, FlakyVoice, server_info
from botson.reliability.rig import Rig, start_rig

TURNS_PER_CONVERSATION = 10
WARM_UP_SHARE = 0.1
"""The first tenth of the turns (at least one) is warm-up: memory is measured after it."""


def process_stats() -> dict[str, float]:
    """This process's resident memory (MB), open descriptors and OS threads, from /proc."""
    status = Path("/proc/self/status").read_text()
    fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
    return {"rss_mb": round(int(fields["VmRSS"].split()[0]) / 1024, 1),
            "fds": len(os.listdir("/proc/self/fd")), "threads": int(fields["Threads"])}


def spread_ms(values: list[float]) -> dict[str, float | None]:
    """Median and p95 of a list of milliseconds (None when empty)."""
    if not values:
        return {"median": None, "p95": None}
    return {"median": round(float(np.median(values)), 1), "p95": round(float(np.percentile(values, 95)), 1)}


@dataclass
class SoakLog:
    """What the soak saw, turn by turn."""

    first_audio_ms: list[float | None] = field(default_factory=list)
    failed: list[int] = field(default_factory=list)
    stats: dict[str, dict[str, float]] = field(default_factory=dict)
    memory: dict[str, dict[str, Any]] = field(default_factory=dict)
    """memory_snapshot() after the warm-up and at the end."""

    def tenth(self, last: bool) -> dict[str, float | None]:
        """First-audio median and p95 over the first (or last) tenth of the turns."""
        size = max(1, len(self.first_audio_ms) // 10)
        part = self.first_audio_ms[-size:] if last else self.first_audio_ms[:size]
        return spread_ms([v for v in part if v is not None])


async def run_soak(turns: int, audio: bool = False, fault_rate: float = 0.0, seed: int = 1,
                   voice: str = "profile", folder: Path | None = None) -> dict[str, Any]:
    """Run the soak and return its report (the fields `botson soak --json` prints)."""
    if turns < 1 or not 0.0 <= fault_rate <= 1.0:
        raise ValueError(f"turns {turns} / faults {fault_rate}: turns must be >= 1 and faults from 0 to 1")
    work = Path(folder or tempfile.mkdtemp(prefix="botson-soak-"))
    server = FaultServer(fault_rate=fault_rate, seed=seed, stall_s=2.0)
    rig = await start_rig(work, voice=voice, audio=audio, server=server,
                          overrides={"brain.stall_timeout_s": 1.0, "record.path": str(work / "soak.sqlite")})
    flaky = FlakyVoice(rig.robot.tts, fault_rate, seed)
    rig.robot.tts = flaky
    log = SoakLog()
    log.stats["start"] = process_stats()
    started_s = time.monotonic()
    try:
        await _turns(rig, turns, audio, log)
    finally:
        await rig.robot.malloc_trim.settled()
        log.stats["end"], log.memory["end"] = process_stats(), memory_snapshot()
        await rig.close()
    report = _report(turns, fault_rate, log, server, flaky, time.monotonic() - started_s, work)
    return {**report, "memory": where_memory_went(log.memory.get("after_warmup", {}), log.memory["end"],
                                                  rig.robot.malloc_trim)}


async def _turns(rig: Rig, turns: int, audio: bool, log: SoakLog) -> None:
    """Every turn, ten a conversation; the warm-up stats after the first tenth."""
    wavs = [load_utterance(path) for _, path in ensure_bench_utterances()] if audio else []
    warm_up = max(1, int(turns * WARM_UP_SHARE))
    for index in range(turns):
        if index and index % TURNS_PER_CONVERSATION == 0:
            await rig.robot.new_conversation({"mode": "soak"})
        rig.events.clear()  # the soak keeps no history of its own (it would grow)
        rig.server.requests.clear()
        if rig.backup:
            rig.backup.requests.clear()
        text = BENCH_UTTERANCES[index % len(BENCH_UTTERANCES)]
        result = await (rig.speak(wavs[index % len(wavs)]) if audio else rig.say(text))
        turn = result.turn if result else rig.robot.turn
        heard = rig.heard(turn)
        if not heard:
            log.failed.append(index + 1)
        log.first_audio_ms.append(result.timings_ms.get("first_audio") if result and heard else None)
        if index + 1 == warm_up:
            await rig.robot.malloc_trim.settled()
            log.stats["after_warmup"], log.memory["after_warmup"] = process_stats(), memory_snapshot()


def _report(turns: int, fault_rate: float, log: SoakLog, server: FaultServer, flaky: FlakyVoice,
            seconds: float, work: Path) -> dict[str, Any]:
    """The JSON report."""
    start, warm, end = log.stats["start"], log.stats.get("after_warmup", log.stats["start"]), log.stats["end"]
    first, last = log.tenth(last=False), log.tenth(last=True)
    growth = None if not first["p95"] or not last["p95"] else round(100 * (last["p95"] / first["p95"] - 1), 1)
    return {
        "turns": turns, "failed_turns": len(log.failed), "failed_turn_numbers": log.failed[:50],
        "fault_rate": fault_rate, "faults_injected": {**server_info(server), "voice_sentence": flaky.failed},
        "rss_mb_start": start["rss_mb"], "rss_mb_after_warmup": warm["rss_mb"], "rss_mb_end": end["rss_mb"],
        "rss_growth_after_warmup_mb": round(end["rss_mb"] - warm["rss_mb"], 1),
        "open_fds_start": start["fds"], "open_fds_after_warmup": warm["fds"], "open_fds_end": end["fds"],
        "threads_start": start["threads"], "threads_after_warmup": warm["threads"], "threads_end": end["threads"],
        "first_audio_ms_first_tenth": first, "first_audio_ms_last_tenth": last,
        "first_audio_p95_change_pct": growth, "seconds": round(seconds, 1), "record": str(work / "soak.sqlite"),
    }
