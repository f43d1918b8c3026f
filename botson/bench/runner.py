"""The turn-latency benchmark: recorded utterances through the streaming robot and the paper's loop.

Both pipelines share one set of engines (real VAD, faster-whisper, the chosen
LLM, piper, the simulated body) and one fake mic; sound goes to a real-time
RecordingSpeaker. Turns alternate (streaming, then paper, on the same
utterance) so that the ratio is fair even when the machine is busy. Every
number is read from the events on the robot's bus.
"""

from __future__ import annotations

import asyncio
import resource
import time
from dataclasses import asdict, dataclass, field
from typing import Any

from botson.bench.meter import EngineMeter, MeteredSTT, MeteredTTS
from botson.bench.paper import PaperPipeline
from botson.bench.stats import summarize
from botson.bench.utterances import ensure_bench_utterances, load_utterance
from botson.config import Config
from botson.conversation import Robot
from botson.events import Event, SpeechEnded
from botson.profile import Profile

STAGES = {
    "speech_end_detected": "speech_ended",
    "transcript_ready": "transcript",
    "first_token": "first_token",
    "sentiment_known": "sentiment_known",
    "gesture_start": "gesture_started",
    "first_audio": "audio_started",
    "turn_done": "turn_done",
}
"""Reported stage → the event whose first occurrence in the turn marks it."""
REALTIME_STAGES = {"server_first_audio": "reply_audio_arrived"}
"""Stages only a realtime model's turns have."""
PIPELINES = ("streaming", "paper")
PAPER_TURN_BASE = 100000
"""Paper turns are numbered from here, so their events never mix with the robot's turns."""


@dataclass
class BenchTurn:
    """One measured turn."""

    pipeline: str
    turn: int
    said: str
    transcript: str
    reply: str
    sentiment: str
    timings_ms: dict[str, float]
    """Stage → ms after the last voiced frame of the person's speech."""
    cpu_ms: float
    """CPU time of the whole process during the turn (listening included), milliseconds."""
    speculation: str = ""
    """'used', 'dropped' or '' (see TurnResult.speculation)."""


@dataclass
class BenchOptions:
    """What to run."""

    turns: int = 8
    pipelines: tuple[str, ...] = PIPELINES
    idle_s: float = 10.0
    """How long to watch a robot wait for the button (0: skip)."""


class EventLog:
    """First event of each kind per turn, from the bus."""

    def __init__(self) -> None:
        self.first: dict[tuple[int, str], Event] = {}

    def see(self, event: Event) -> None:
        """Keep the first event of its kind in its turn."""
        self.first.setdefault((event.turn, event.kind), event)

    def timings_ms(self, turn: int) -> dict[str, float]:
        """Each stage of a turn in ms from the end of the person's speech (and gesture lead)."""
        ended = self.first.get((turn, "speech_ended"))
        if not isinstance(ended, SpeechEnded):
            return {}
        zero = ended.speech_end_at_ms
        table = {stage: round(self.first[(turn, kind)].at_ms - zero, 1)
                 for stage, kind in {**STAGES, **REALTIME_STAGES}.items() if (turn, kind) in self.first}
        if "gesture_start" in table and "first_audio" in table:
            table["gesture_lead"] = round(table["first_audio"] - table["gesture_start"], 1)
        if "server_first_audio" in table and "first_audio" in table:  # a realtime model: Botson's own overhead
            table["own_overhead"] = round(table["first_audio"] - table["server_first_audio"], 1)
        return table


def cpu_s() -> float:
    """CPU time (user + system) of this process so far, seconds."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def peak_memory_mb() -> float:
    """Peak resident memory of this process (ru_maxrss), MB."""
    return round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)


async def run_bench(robot: Robot, mic: Any, options: BenchOptions) -> dict[str, Any]:
    """Run the turns and the idle measurement; everything as JSON-ready data."""
    log = EventLog()
    robot.bus.listen(log.see)
    await robot.start()
    meter = _meter_engines(robot)
    paper = PaperPipeline(robot) if "paper" in options.pipelines else None
    utterances = [(text, load_utterance(path)) for text, path in ensure_bench_utterances()]
    measured: dict[str, list[BenchTurn]] = {name: [] for name in options.pipelines}
    for index in range(options.turns):
        said, audio = utterances[index % len(utterances)]
        if index % len(utterances) == 0:
            await robot.new_conversation({"mode": "bench"})
            if paper:
                paper.new_conversation()
        if "streaming" in options.pipelines:
            meter.label = "streaming"
            measured["streaming"].append(await _streaming_turn(robot, mic, audio, said, log))
        if paper:
            meter.label = "paper"
            measured["paper"].append(await _paper_turn(paper, mic, audio, said, log, index))
    report: dict[str, Any] = {name: _pipeline_report(turns) for name, turns in measured.items()}
    report["engines"] = meter.report()
    if options.idle_s > 0:
        report["idle"] = await measure_idle(robot, options.idle_s)
    return report


def _meter_engines(robot: Robot) -> EngineMeter:
    """Time every recogniser and voice call from now on (the eager wrapper keeps working)."""
    meter = EngineMeter()
    robot.tts = MeteredTTS(robot.tts, meter)
    ears = robot.ears
    if ears is not None:
        if hasattr(ears.stt, "stt"):  # the eager transcriber: meter the recogniser inside it
            ears.stt.stt = MeteredSTT(ears.stt.stt, meter)  # type: ignore[attr-defined]
        else:
            ears.stt = MeteredSTT(ears.stt, meter)
    return meter


async def _streaming_turn(robot: Robot, mic: Any, audio: Any, said: str, log: EventLog) -> BenchTurn:
    """One turn of the streaming robot."""
    mic.play(audio)
    cpu0 = cpu_s()
    result = await robot.hear_and_reply()
    cpu_ms = round((cpu_s() - cpu0) * 1000, 1)
    if result is None:
        return BenchTurn("streaming", robot.turn, said, "", "", "", {}, cpu_ms)
    return BenchTurn("streaming", result.turn, said, result.transcript, result.reply, result.sentiment,
                     log.timings_ms(result.turn), cpu_ms, result.speculation)


async def _paper_turn(paper: PaperPipeline, mic: Any, audio: Any, said: str, log: EventLog,
                      index: int) -> BenchTurn:
    """One turn of the paper's sequential loop."""
    turn = PAPER_TURN_BASE + index + 1
    mic.play(audio)
    cpu0 = cpu_s()
    result = await paper.hear_and_reply(turn)
    cpu_ms = round((cpu_s() - cpu0) * 1000, 1)
    if result is None:
        return BenchTurn("paper", turn, said, "", "", "", {}, cpu_ms)
    return BenchTurn("paper", turn, said, result.transcript, result.reply, result.sentiment,
                     log.timings_ms(turn), cpu_ms)


def _pipeline_report(turns: list[BenchTurn]) -> dict[str, Any]:
    """Per-turn rows, median/p95 per stage, CPU, how often the gesture led the voice and speculation was used."""
    timed = [t.timings_ms for t in turns if t.timings_ms]
    leads = [t["gesture_lead"] for t in timed if "gesture_lead" in t]
    return {
        "turns": [asdict(t) for t in turns],
        "summary": summarize(timed),
        "cpu_ms_per_turn": summarize([{"cpu_ms": t.cpu_ms} for t in turns]).get("cpu_ms", {}),
        "gesture_not_after_voice": f"{sum(1 for lead in leads if lead >= 0)}/{len(leads)}",
        "heard": f"{len(timed)}/{len(turns)}",
        "speculative_reply_used": f"{sum(1 for t in turns if t.speculation == 'used')}/{len(turns)}",
    }


async def measure_idle(robot: Robot, seconds: float) -> dict[str, float]:
    """CPU used by a robot waiting for the button for `seconds` (nobody presses)."""
    from botson.trigger.triggers import PressTrigger

    trigger = PressTrigger()
    task = asyncio.create_task(robot.run(trigger))
    await asyncio.sleep(0.2)
    wall0, cpu0 = time.monotonic(), cpu_s()
    await asyncio.sleep(seconds)
    wall_s, used_s = time.monotonic() - wall0, cpu_s() - cpu0
    trigger.close()
    await asyncio.wait_for(task, timeout=5.0)
    return {"seconds": round(wall_s, 2), "cpu_s": round(used_s, 3),
            "cpu_percent": round(100.0 * used_s / wall_s, 2)}


def ratio(report: dict[str, Any], stage: str = "first_audio") -> float | None:
    """Paper median / streaming median for a stage (voice-to-voice by default)."""
    try:
        paper = report["paper"]["summary"][stage]["median"]
        streaming = report["streaming"]["summary"][stage]["median"]
    except KeyError:
        return None
    return round(paper / streaming, 2) if streaming > 0 else None


@dataclass
class BenchSetup:
    """What the run was: model, profile, engines, load time."""

    model: str
    profile: str
    end_silence_ms: int
    engines: dict[str, str] = field(default_factory=dict)
    load_s: float = 0.0
    speculative_reply: bool = False
    """The streaming robot started its reply during the end silence (the paper's loop never does)."""


def describe_setup(robot: Robot, config: Config, profile: Profile, model: str, load_s: float) -> BenchSetup:
    """The run's setup, for the report."""
    assert robot.ears is not None
    engines = {"vad": config.ears.vad, "llm_threads": str(config.brain.threads), "stt": f"{robot.ears.stt.name}:{config.ears.whisper_model}",
               "brain": robot.brain.backends[0].name if robot.brain.backends else "",
               "tts": robot.tts.name, "body": robot.body.name, "speaker": robot.speaker.name}
    end_silence_ms = getattr(robot.ears.endpointer, "end_silence_ms", 0)
    return BenchSetup(model, profile.name, int(end_silence_ms), engines, round(load_s, 2), robot.speculative)
