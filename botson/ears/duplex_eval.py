"""Duplex at the ears level: barge-in and self-hearing on scripted turns in a simulated room.

For each (gain, delay) one session runs every turn twice, once with the person quiet (the robot must not
interrupt itself) and once with the person cutting in (it must notice, and fast). All through the real
ears: room -> mic -> echo canceller -> barge-in detector, faster than real time on the room's clock. The
robot's audio is not stopped at the detection: reaction time is the person's onset in audio time to the
detector's verdict. `botson eval duplex --ears-only` runs it (botson.ears.duplex_cli); the default, through
the real turn loop, is botson.conversation.duplex_eval.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.config import EarsConfig
from botson.ears.bargein import BARGE_IN, PAUSE, PAUSE_AFTER_MS, RESUME, BargeInDetector
from botson.ears.base import FRAME_MS, SpeechToText
from botson.ears.duplex_script import NOISES, Turn, scripted_turn
from botson.ears.echo import EchoCancelledSource, echo_canceller, words_canceller
from botson.ears.echo_reference import EchoReference
from botson.ears.metrics import percentile, wer
from botson.ears.room import SAMPLES_PER_MS, Room, RoomAcoustics
from botson.ears.scripted_voice import ScriptedVoice
from botson.ears.sources import FakeMic
from botson.ears.vad import make_vad
from botson.errors import ConfigError

FRAME_SAMPLES = SPEECH_RATE_HZ * FRAME_MS // 1000
KINDS = ("quiet", "barge_in", "noise")
MARGIN_MS = 300.0
"""Audio kept on either side of the person's phrase for the recogniser, milliseconds."""


@dataclass
class Session:
    """One condition's room, mic, canceller and detector, on one clock from 0."""

    room: Room
    engine: str = "webrtc+speex"
    """ears.echo_cancel: the canceller (and with 'webrtc+speex' the words' second one)."""
    reference: EchoReference = field(default_factory=EchoReference)
    mic: FakeMic = field(default_factory=FakeMic)
    stage: EchoCancelledSource | None = None
    clock_ms: float = 0.0
    cpu_s: float = 0.0
    raw_energy: float = 0.0
    cancelled_energy: float = 0.0

    def __post_init__(self) -> None:
        canceller, reason = echo_canceller(self.engine)
        if canceller is None:
            raise ConfigError(f"botson eval duplex: {reason}")
        self.stage = EchoCancelledSource(self.mic, canceller, self.reference, words=words_canceller(self.engine)[0])
        self._frames = self.stage.frames()

    async def frame(self) -> np.ndarray:
        """The next echo-cancelled frame."""
        return await self._frames.__anext__()


@dataclass
class TurnOutcome:
    """What the detector and the voice did in one turn (milliseconds from the turn's start)."""

    kind: str
    """quiet, barge_in or noise (the person is silent, cuts in, or a cough, door or short word sounds)."""
    detected_ms: float | None
    onset_ms: float
    heard: Audio
    detector_onset_ms: float | None = None
    """Where the detector put the onset of the burst it called a barge-in (after what the canceller ate)."""
    pause_ms: float | None = None
    """When the detector said PAUSE in that burst (or BARGE_IN, if it never paused)."""
    silent_ms: float | None = None
    """When the robot's audio stopped at the speaker (the fade's end), with robot_stops."""
    pauses: int = 0
    """PAUSE verdicts in the turn (in a quiet or noise turn: a false fade)."""


async def play_turn(session: Session, turn: Turn, detector: BargeInDetector, robot_stops: bool = False,
                    kind: str = "") -> TurnOutcome:
    """Play the turn frame by frame through the room and the ears; with robot_stops the reply pauses at
    PAUSE, resumes at RESUME and stops at BARGE_IN, as the turn loop's voice does."""
    start_ms = session.clock_ms
    if turn.person is not None:
        session.room.say(turn.person, start_ms + turn.person_at_ms)
    voice = ScriptedVoice(turn.reply.samples, turn.reply_at_ms, SAMPLES_PER_MS)
    outcome = TurnOutcome(kind or ("barge_in" if turn.person is not None else "quiet"), None, turn.person_at_ms,
                          Audio.silence(0))
    detector.reset(0.0)
    cleaned = []
    for index in range(int(turn.duration_ms // FRAME_MS)):
        _speak(session, voice, index * FRAME_MS)
        at = int((start_ms + index * FRAME_MS) * SAMPLES_PER_MS)
        session.mic.play(Audio(session.room.hear(at, FRAME_SAMPLES), SPEECH_RATE_HZ))
        started = time.process_time()
        frame = await session.frame()
        stage = session.stage
        assert stage is not None
        verdict = detector.push(frame, raw=stage.last_input, kept=detector.for_replay(stage, frame),
                                linear=stage.last_linear)
        session.cpu_s += time.process_time() - started
        _follow(verdict, detector, voice, outcome, robot_stops)
        cleaned.append(frame)
        if turn.person is None:
            _count_echo(session)
    session.reference.end_run()
    session.clock_ms += index * FRAME_MS + FRAME_MS
    outcome.silent_ms = voice.silent_at_ms if robot_stops else None
    outcome.heard = _heard(detector, cleaned, turn)
    return outcome


def _follow(verdict: str | None, detector: BargeInDetector, voice: ScriptedVoice, outcome: TurnOutcome,
            robot_stops: bool) -> None:
    """Note the verdict in the outcome and, with robot_stops, do to the voice what the turn loop does."""
    if verdict == PAUSE:
        outcome.pauses += 1
        outcome.pause_ms = detector.position_ms
        if robot_stops:
            voice.pause()
    elif verdict == RESUME:
        outcome.pause_ms = None
        if robot_stops:
            voice.resume()
    elif verdict == BARGE_IN and detector.detected is not None:
        outcome.detected_ms = detector.detected.detected_audio_ms
        outcome.detector_onset_ms = detector.detected.audio_ms
        outcome.pause_ms = outcome.pause_ms if outcome.pause_ms is not None else outcome.detected_ms
        if robot_stops:
            voice.stop()


def _heard(detector: BargeInDetector, cleaned: list[np.ndarray], turn: Turn) -> Audio:
    """What the next listen transcribes of the person: after a barge-in, the detector's replay (pre-roll, burst
    and every frame after it) up to the phrase's end; else the cleaned mic around the phrase."""
    if turn.person is None:
        return Audio.silence(0)
    end_ms = turn.person_at_ms + turn.person.duration_ms + MARGIN_MS
    if detector.detected is None:
        return _phrase(Audio(np.concatenate(cleaned), SPEECH_RATE_HZ), turn.person_at_ms, turn.person.duration_ms)
    replay = np.concatenate(detector.heard_frames())
    replay_start_ms = len(cleaned) * FRAME_MS - len(replay) / SAMPLES_PER_MS
    keep = int(max(0.0, end_ms - replay_start_ms) * SAMPLES_PER_MS)
    return Audio(replay[:keep], SPEECH_RATE_HZ)


def _speak(session: Session, voice: ScriptedVoice, at_ms: float) -> None:
    """The speaker's frame at turn time at_ms: into the room and the reference (nothing while silent)."""
    block = voice.block(at_ms, FRAME_SAMPLES)
    if not block.any():
        session.reference.end_run()  # the playback is over or paused (as the speaker says when its stream ends)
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
                             robot_stops: bool = False, pause_after_ms: int = PAUSE_AFTER_MS,
                             engine: str = "webrtc+speex") -> dict[str, Any]:
    """One session of `turns` quiet, `turns` barge-in and `turns` noise turns; the row of the table."""
    acoustics = RoomAcoustics(delay_ms=delay_ms, gain=gain, seed=seed)
    session = Session(Room(acoustics), engine)
    detector = BargeInDetector(make_vad(EarsConfig()), min_speech_ms, pause_after_ms)
    rng = np.random.default_rng(seed)
    outcomes: list[TurnOutcome] = []
    talking: list[tuple[str, str]] = []
    alone: list[tuple[str, str]] = []
    for index in range(turns):
        for kind in KINDS:
            turn = scripted_turn(index, kind == "barge_in", rng) if kind != "noise" else noise_turn(index, rng)
            outcome = await play_turn(session, turn, detector, robot_stops, kind)
            outcomes.append(outcome)
            hit = outcome.detected_ms is not None and outcome.detected_ms >= outcome.onset_ms
            if kind == "barge_in" and hit and stt is not None and len(talking) < wer_turns:
                talking.append((turn.person_text, await asyncio.to_thread(stt.transcribe, outcome.heard)))
                alone.append((turn.person_text, await asyncio.to_thread(stt.transcribe, _alone(turn, acoustics))))
    audio_s = session.clock_ms / 1000.0
    row = _row(gain, delay_ms, turns, outcomes, talking, alone, session, audio_s)
    return {**row, "echo_cancel": engine, "robot_stops": robot_stops, "pause_after_ms": pause_after_ms}


def noise_turn(index: int, rng: np.random.Generator) -> Turn:
    """A quiet turn with a cough, a door or 200 ms of a word over the reply, 0.8 s to 2.5 s into it."""
    quiet = scripted_turn(index, False, rng)
    name, make = list(NOISES.items())[index % len(NOISES)]
    latest_ms = max(900.0, min(2500.0, quiet.reply.duration_ms - 800.0))
    return Turn(quiet.reply, quiet.reply_at_ms, make(), name, quiet.reply_at_ms + float(rng.uniform(800.0, latest_ms)))


def _row(gain: float, delay_ms: float, turns: int, outcomes: list[TurnOutcome], talking: list[tuple[str, str]],
         alone: list[tuple[str, str]], session: Session, audio_s: float) -> dict[str, Any]:
    """The numbers of one condition."""
    removed = 10 * np.log10(session.raw_energy / max(session.cancelled_energy, 1e-9)) if session.raw_energy else None
    barge = [o for o in outcomes if o.kind == "barge_in"]
    hits = [o for o in barge if o.detected_ms is not None and o.detected_ms >= o.onset_ms]
    others = [o for o in outcomes if o.kind != "barge_in"]
    return {
        "gain": gain, "delay_ms": delay_ms, "turns": turns,
        "self_interruptions": sum(o.detected_ms is not None for o in outcomes if o.kind == "quiet")
        + len([o for o in barge if o.detected_ms is not None]) - len(hits),
        "missed_barge_ins": sum(o.detected_ms is None for o in barge),
        **_reaction(hits),
        "false_fades": sum(o.pauses for o in others),
        "false_fades_on_noise": sum(o.pauses for o in others if o.kind == "noise"),
        "false_stops": sum(o.detected_ms is not None for o in outcomes if o.kind == "noise"),
        "wer_while_robot_talks": round(wer(talking), 3) if talking else None,
        "wer_without_echo": round(wer(alone), 3) if alone else None,
        "echo_removed_db": round(float(removed), 1) if removed is not None else None,
        "cpu_percent_of_core": round(100.0 * session.cpu_s / audio_s, 2) if audio_s else None,
        "heard_while_talking": [hyp for _, hyp in talking],
    }


def _reaction(hits: list[TurnOutcome]) -> dict[str, float | None]:
    """Reaction (onset -> audio stopped at the speaker; without robot_stops, -> the BARGE_IN verdict) and its parts:
    onset -> the detector's onset (the canceller's bite), -> PAUSE (the detector's wait), -> silent (the fade)."""
    def ends(o: TurnOutcome) -> float:
        return o.silent_ms if o.silent_ms is not None else o.detected_ms  # type: ignore[return-value]

    parts = {
        "reaction": [ends(o) - o.onset_ms for o in hits],
        "onset_lost": [o.detector_onset_ms - o.onset_ms for o in hits if o.detector_onset_ms is not None],
        "onset_to_pause": [o.pause_ms - o.detector_onset_ms for o in hits
                           if o.pause_ms is not None and o.detector_onset_ms is not None],
        "pause_to_silent": [o.silent_ms - o.pause_ms for o in hits if o.silent_ms is not None and o.pause_ms is not None],
    }
    row: dict[str, float | None] = {"reaction_median_ms": percentile(parts["reaction"], 50),
                                    "reaction_p95_ms": percentile(parts["reaction"], 95)}
    for name in ("onset_lost", "onset_to_pause", "pause_to_silent"):
        row[f"{name}_median_ms"] = percentile(parts[name], 50)
    return row


TABLE_COLUMNS = (("echo cancel", "echo_cancel"), ("robot stops", "robot_stops"), ("pause after ms", "pause_after_ms"), ("gain", "gain"), ("delay ms", "delay_ms"), ("turns", "turns"),
                 ("runs", "runs"), ("self-interruptions", "self_interruptions"), ("missed barge-ins", "missed_barge_ins"),
                 ("reaction median ms", "reaction_median_ms"), ("reaction p95 ms", "reaction_p95_ms"),
                 ("onset lost ms", "onset_lost_median_ms"), ("onset to pause ms", "onset_to_pause_median_ms"),
                 ("pause to silent ms", "pause_to_silent_median_ms"), ("false fades (noise)", "false_fades"),
                 ("false stops", "false_stops"), ("WER robot talking", "wer_while_robot_talks"),
                 ("WER no echo", "wer_without_echo"), ("echo removed dB", "echo_removed_db"),
                 ("CPU % of a core", "cpu_percent_of_core"))
"""The table's columns: heading, row key."""


def table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    def show(row: dict[str, Any], key: str) -> str:
        value = row.get(key)
        if key == "robot_stops":
            return "yes" if value else "no"
        if key == "false_fades":
            return f"{value} ({row.get('false_fades_on_noise')})"
        return "-" if value is None else f"{value:.0f}" if isinstance(value, float) and abs(value) >= 10 else str(value)

    lines = ["| " + " | ".join(h for h, _ in TABLE_COLUMNS) + " |", "|" + "---|" * len(TABLE_COLUMNS)]
    lines += ["| " + " | ".join(show(r, k) for _, k in TABLE_COLUMNS) + " |" for r in rows]
    return "\n".join(lines)
