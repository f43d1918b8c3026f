"""Duplex: barge-in and self-hearing on scripted turns in a simulated room, over echo gains and delays.

By default through the real turn loop, in real time (botson.conversation.duplex_eval:
reaction = person's onset -> the robot's voice silent at the speaker, false stops on
noises, WER of the words said over the robot), medians over --runs. With --ears-only,
for each (gain, delay) one session runs at the ears level: every turn twice, once with the person quiet
(the robot must not interrupt itself) and once with the person cutting in (it must
notice, and fast). All through the real ears: room -> mic -> echo canceller -> barge-in
detector, faster than real time on the room's clock. The robot's audio is not stopped
at the detection (ears level): reaction time is the person's onset in audio time to
the detector's verdict.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.config import EarsConfig, VoiceConfig
from botson.ears.bargein import BARGE_IN, BargeInDetector
from botson.ears.base import FRAME_MS, SpeechToText
from botson.ears.duplex_script import Turn, scripted_turn
from botson.ears.echo import EchoCancelledSource, WebrtcEchoCanceller
from botson.ears.echo_reference import EchoReference
from botson.ears.metrics import percentile, wer
from botson.ears.room import SAMPLES_PER_MS, Room, RoomAcoustics
from botson.ears.sources import FakeMic
from botson.ears.vad import make_vad

FRAME_SAMPLES = SPEECH_RATE_HZ * FRAME_MS // 1000
FADE_MS = 40.0
"""With --robot-stops, the voice fades out over this once the barge-in is detected, milliseconds."""
MARGIN_MS = 300.0
"""Audio kept on either side of the person's phrase for the recogniser, milliseconds."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `botson eval duplex`."""
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--gains", default="0.25,0.5,1.0", help="echo gains to sweep (1.0: as loud as the person)")
    parser.add_argument("--delays-ms", default="20,80", help="speaker-to-mic delays to sweep, milliseconds")
    parser.add_argument("--turns", type=int, default=20, help="turns per condition (each run quiet and with a barge-in)")
    parser.add_argument("--wer-turns", type=int, default=5, help="barge-in turns per condition whose words are recognised")
    parser.add_argument("--min-speech-ms", type=int, default=EarsConfig().barge_in_min_speech_ms,
                        help="speech that counts as a barge-in (ears.barge_in_min_speech_ms)")
    parser.add_argument("--robot-stops", action="store_true",
                        help="fade the reply out at the detection, as the turn loop does (else it talks on)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--ears-only", action="store_true",
                        help="frame-level sweep of room -> canceller -> detector, faster than real time (no turn loop)")
    parser.add_argument("--runs", type=int, default=3, help="turn-loop runs per condition (medians are reported)")
    parser.add_argument("--barge-ins", type=int, default=5, help="turn loop: turns where the person cuts in, per run")
    parser.add_argument("--quiet", type=int, default=3, help="turn loop: turns where the person only listens, per run")
    parser.add_argument("--noises", type=int, default=3, help="turn loop: turns with a cough, a door or a short word")
    parser.add_argument("--speaker-rate-hz", type=int, default=22050, help="turn loop: the fake speaker's rate")


def run(args: argparse.Namespace) -> int:
    """Run every condition and print the table (or JSON)."""
    from botson.ears.stt import make_stt

    if not args.ears_only:
        return run_loop(args, make_stt(EarsConfig()))

    stt = make_stt(EarsConfig()) if args.wer_turns > 0 else None
    rows = []
    for gain in _floats(args.gains):
        for delay_ms in _floats(args.delays_ms):
            rows.append(asyncio.run(evaluate_condition(gain, delay_ms, args.turns, args.wer_turns, stt,
                                                       args.min_speech_ms, args.seed, args.robot_stops)))
    print(json.dumps(rows, indent=1) if args.json else table(rows))
    return 0


def run_loop(args: argparse.Namespace, stt: SpeechToText) -> int:
    """Every (gain, delay) through the turn loop, --runs times each; print the medians."""
    from botson.conversation import duplex_eval as loop
    from botson.profile import load_profile
    from botson.voice.tts import make_tts

    tts = make_tts(VoiceConfig(), load_profile("botson"))
    plan = loop.plan_turns(args.barge_ins, args.quiet, args.noises)
    runs = []
    for run_index in range(args.runs):
        rows = []
        for gain in _floats(args.gains):
            for delay_ms in _floats(args.delays_ms):
                rows.append(asyncio.run(loop.evaluate_condition(gain, delay_ms, plan, stt, tts, args.speaker_rate_hz,
                                                                args.seed + run_index)))
                print(f"botson eval duplex: run {run_index + 1}/{args.runs}, gain {gain}, delay {delay_ms:.0f} ms: "
                      f"{rows[-1]['missed_barge_ins']} missed, {rows[-1]['self_interruptions']} self-interruptions",
                      file=sys.stderr, flush=True)
        runs.append(rows)
    medians = loop.median_rows(runs)
    print(json.dumps({"medians": medians, "runs": runs}, indent=1) if args.json else loop.loop_table(medians))
    return 0


def _floats(text: str) -> list[float]:
    """'0.5,1' -> [0.5, 1.0]."""
    return [float(v) for v in text.split(",") if v.strip()]


@dataclass
class Session:
    """One condition's room, mic, canceller and detector, on one clock from 0."""

    room: Room
    reference: EchoReference = field(default_factory=EchoReference)
    mic: FakeMic = field(default_factory=FakeMic)
    stage: EchoCancelledSource | None = None
    clock_ms: float = 0.0
    cpu_s: float = 0.0
    raw_energy: float = 0.0
    cancelled_energy: float = 0.0

    def __post_init__(self) -> None:
        self.stage = EchoCancelledSource(self.mic, WebrtcEchoCanceller(), self.reference)
        self._frames = self.stage.frames()

    async def frame(self) -> np.ndarray:
        """The next echo-cancelled frame."""
        return await self._frames.__anext__()


@dataclass
class TurnOutcome:
    """What the detector did in one turn (milliseconds from the turn's start)."""

    barge_in: bool
    detected_ms: float | None
    onset_ms: float
    heard: Audio


async def play_turn(session: Session, turn: Turn, detector: BargeInDetector, robot_stops: bool = False) -> TurnOutcome:
    """Play the turn frame by frame through the room and the ears; with robot_stops the reply fades out
    over FADE_MS once the person is detected (as the turn loop does on a barge-in)."""
    start_ms = session.clock_ms
    if turn.person is not None:
        session.room.say(turn.person, start_ms + turn.person_at_ms)
    count = int(turn.duration_ms // FRAME_MS)
    detector.reset(0.0)
    detected: float | None = None
    cleaned = []
    for index in range(count):
        stop_ms = detected if robot_stops else None
        _speak(session, turn, index * FRAME_MS, stop_ms)
        at = int((start_ms + index * FRAME_MS) * SAMPLES_PER_MS)
        session.mic.play(Audio(session.room.hear(at, FRAME_SAMPLES), SPEECH_RATE_HZ))
        started = time.process_time()
        frame = await session.frame()
        verdict = detector.push(frame, raw=session.stage.last_input if session.stage else None)
        session.cpu_s += time.process_time() - started
        if verdict == BARGE_IN and detector.detected is not None:
            detected = detector.detected.detected_audio_ms
        cleaned.append(frame)
        if turn.person is None:
            _count_echo(session)
    session.reference.end_run()
    session.clock_ms += count * FRAME_MS
    heard = Audio(np.concatenate(cleaned), SPEECH_RATE_HZ)
    return TurnOutcome(turn.person is not None, detected, turn.person_at_ms, heard)


def _speak(session: Session, turn: Turn, at_ms: float, stop_ms: float | None) -> None:
    """The speaker's frame at turn time at_ms: into the room and the reference (faded out after stop_ms)."""
    offset = int((at_ms - turn.reply_at_ms) * SAMPLES_PER_MS)
    if offset >= len(turn.reply.samples):
        session.reference.end_run()  # the playback is over (as the speaker says when its stream ends)
    if offset < 0 or offset >= len(turn.reply.samples):
        return
    block = turn.reply.samples[offset : offset + FRAME_SAMPLES].astype(np.float64)
    if stop_ms is not None:
        times_ms = at_ms + np.arange(len(block)) / SAMPLES_PER_MS
        block *= np.clip(1.0 - (times_ms - stop_ms) / FADE_MS, 0.0, 1.0)
        if not block.any():
            session.reference.end_run()
            return
    samples = block.astype(np.int16)
    where_ms = session.clock_ms + at_ms
    session.room.play(samples, int(where_ms * SAMPLES_PER_MS))
    session.reference.write(samples, SPEECH_RATE_HZ, where_ms)


def _count_echo(session: Session) -> None:
    """Add the frame's energy before the canceller and after it."""
    stage = session.stage
    assert stage is not None and stage.last_input is not None and stage.last_cancelled is not None
    session.raw_energy += float(np.sum(stage.last_input.astype(np.float64) ** 2))
    session.cancelled_energy += float(np.sum(stage.last_cancelled.astype(np.float64) ** 2))


def _phrase(audio: Audio, at_ms: float, duration_ms: float) -> Audio:
    """The stretch of audio around a phrase (MARGIN_MS either side)."""
    lo = int(max(0.0, at_ms - MARGIN_MS) * SAMPLES_PER_MS)
    hi = int((at_ms + duration_ms + MARGIN_MS) * SAMPLES_PER_MS)
    return Audio(audio.samples[lo:hi], SPEECH_RATE_HZ)


def _alone(turn: Turn, acoustics: RoomAcoustics) -> Audio:
    """The person's phrase through the same room without the robot (no echo, today's ears)."""
    assert turn.person is not None
    room = Room(acoustics)
    room.say(turn.person, MARGIN_MS)
    return Audio(room.hear(0, int((turn.person.duration_ms + 2 * MARGIN_MS) * SAMPLES_PER_MS)), SPEECH_RATE_HZ)


async def evaluate_condition(gain: float, delay_ms: float, turns: int, wer_turns: int,
                             stt: SpeechToText | None, min_speech_ms: int, seed: int,
                             robot_stops: bool = False) -> dict[str, Any]:
    """One session of `turns` quiet and `turns` barge-in turns; the row of the table."""
    acoustics = RoomAcoustics(delay_ms=delay_ms, gain=gain, seed=seed)
    session = Session(Room(acoustics))
    detector = BargeInDetector(make_vad(EarsConfig()), min_speech_ms)
    rng = np.random.default_rng(seed)
    self_interruptions, missed = 0, 0
    reactions: list[float] = []
    talking: list[tuple[str, str]] = []
    alone: list[tuple[str, str]] = []
    for index in range(turns):
        for barge_in in (False, True):
            turn = scripted_turn(index, barge_in, rng)
            outcome = await play_turn(session, turn, detector, robot_stops)
            if outcome.detected_ms is not None and (not barge_in or outcome.detected_ms < outcome.onset_ms):
                self_interruptions += 1
            elif barge_in and outcome.detected_ms is None:
                missed += 1
            elif barge_in and outcome.detected_ms is not None:
                reactions.append(outcome.detected_ms - outcome.onset_ms)
            if barge_in and stt is not None and len(talking) < wer_turns and turn.person is not None:
                heard = _phrase(outcome.heard, turn.person_at_ms, turn.person.duration_ms)
                talking.append((turn.person_text, await asyncio.to_thread(stt.transcribe, heard)))
                alone.append((turn.person_text, await asyncio.to_thread(stt.transcribe, _alone(turn, acoustics))))
    audio_s = session.clock_ms / 1000.0
    row = _row(gain, delay_ms, turns, self_interruptions, missed, reactions, talking, alone, session, audio_s)
    return {**row, "robot_stops": robot_stops}


def _row(gain: float, delay_ms: float, turns: int, self_interruptions: int, missed: int, reactions: list[float],
         talking: list[tuple[str, str]], alone: list[tuple[str, str]], session: Session, audio_s: float) -> dict[str, Any]:
    """The numbers of one condition."""
    removed = 10 * np.log10(session.raw_energy / max(session.cancelled_energy, 1e-9)) if session.raw_energy else None
    return {
        "gain": gain, "delay_ms": delay_ms, "turns": turns,
        "self_interruptions": self_interruptions, "missed_barge_ins": missed,
        "reaction_median_ms": percentile(reactions, 50), "reaction_p95_ms": percentile(reactions, 95),
        "wer_while_robot_talks": round(wer(talking), 3) if talking else None,
        "wer_without_echo": round(wer(alone), 3) if alone else None,
        "echo_removed_db": round(float(removed), 1) if removed is not None else None,
        "cpu_percent_of_core": round(100.0 * session.cpu_s / audio_s, 2) if audio_s else None,
        "heard_while_talking": [hyp for _, hyp in talking],
    }


def table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    def show(value: Any) -> str:
        return "-" if value is None else f"{value:.0f}" if isinstance(value, float) and abs(value) >= 10 else str(value)

    lines = ["| robot stops | gain | delay ms | turns | self-interruptions | missed barge-ins | reaction median ms | "
             "reaction p95 ms | WER robot talking | WER no echo | echo removed dB | CPU % of a core |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = ["yes" if r.get("robot_stops") else "no", r["gain"], r["delay_ms"], r["turns"], r["self_interruptions"], r["missed_barge_ins"],
                 r["reaction_median_ms"], r["reaction_p95_ms"], r["wer_while_robot_talks"], r["wer_without_echo"],
                 r["echo_removed_db"], r["cpu_percent_of_core"]]
        lines.append("| " + " | ".join(show(c) for c in cells) + " |")
    return "\n".join(lines)
