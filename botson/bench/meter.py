"""Time and CPU of each engine call (recogniser, voice), for the stage-by-stage table.

CPU is the whole process's getrusage delta over the call: the native threads of
CTranslate2 and onnxruntime are counted (a Python profiler does not see them),
and in a turn these calls hardly overlap with other work.
"""

from __future__ import annotations

import resource
import statistics
import threading
import time
from typing import Any


def _cpu_s() -> float:
    """Process CPU (user + system) so far, seconds."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


class EngineMeter:
    """Collects (wall ms, CPU ms) per call, per engine name."""

    def __init__(self) -> None:
        self.calls: dict[str, list[tuple[float, float]]] = {}
        self.label = ""
        """Prefix of the names recorded from now on (the pipeline whose turn is running)."""
        self._lock = threading.Lock()

    def timed(self, name: str, function: Any, *args: Any) -> Any:
        """Call function(*args) and record its wall and CPU time under name."""
        wall0, cpu0 = time.perf_counter(), _cpu_s()
        try:
            return function(*args)
        finally:
            sample = ((time.perf_counter() - wall0) * 1000, (_cpu_s() - cpu0) * 1000)
            key = f"{self.label}.{name}" if self.label else name
            with self._lock:
                self.calls.setdefault(key, []).append(sample)

    def report(self) -> dict[str, dict[str, float]]:
        """{engine: {calls, median_wall_ms, median_cpu_ms, total_cpu_s}}."""
        out = {}
        for name, samples in self.calls.items():
            out[name] = {"calls": len(samples),
                         "median_wall_ms": round(statistics.median(s[0] for s in samples), 1),
                         "median_cpu_ms": round(statistics.median(s[1] for s in samples), 1),
                         "total_cpu_s": round(sum(s[1] for s in samples) / 1000, 2)}
        return out


class MeteredSTT:
    """A recogniser whose calls are timed."""

    def __init__(self, inner: Any, meter: EngineMeter) -> None:
        self.inner, self.meter, self.name = inner, meter, inner.name

    def transcribe(self, audio: Any) -> str:
        """The inner recogniser's transcript, timed."""
        return str(self.meter.timed("stt", self.inner.transcribe, audio))


class MeteredTTS:
    """A voice whose calls are timed."""

    def __init__(self, inner: Any, meter: EngineMeter) -> None:
        self.inner, self.meter, self.name = inner, meter, inner.name

    def synthesize(self, text: str) -> Any:
        """The inner voice's audio, timed."""
        return self.meter.timed("tts", self.inner.synthesize, text)
