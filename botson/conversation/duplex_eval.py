"""Duplex through the real turn loop: a full-duplex Botson in a simulated room, in real time.

The fake sound device puts the real mic (48 kHz) and speaker classes in a room (delay,
reverberation, echo gain); the robot hears through WebRTC's echo canceller, the one
barge-in detector and the endpointer, answers with piper and a scripted brain, and the
person (espeak-ng voices) asks a question each turn. Per turn kind:

- barge_in: the person cuts in 0.8-2.5 s into the reply. Reaction = the person's onset
  → the robot's voice silent at the speaker, both on the room's clock; the next turn
  transcribes what they said (the replayed barge-in audio and what followed): WER;
- noise: a cough, a door or a 200 ms word during the reply: it must not cut the reply
  (a false stop); a pause that resumed is a falter;
- quiet: the person listens; a cut reply is a self-interruption.

A barge-in turn whose voice went silent before the person's onset is a self-interruption
(and a miss), unless the voice had paused on its own echo (a falter, held up to the
detector's REJOIN_MS for words that may go on) and the barge-in came on the person's
speech: that one is caught (paused_before_onset, counted as a falter, not in the
reaction times). Instrumented with main's speaker (a stream per sentence), one such
turn: voice_paused 318 ms before the onset, barge_in 341 ms after it.

A first reply teaches the canceller the room (not counted).
"""

from __future__ import annotations

import asyncio
import json
import re
import statistics
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.config import Config, EarsConfig
from botson.ears.base import FRAME_MS, SpeechToText
from botson.ears.duplex_script import INTERRUPTIONS, NOISES, REPLIES, at_level, person_phrase
from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.ears.metrics import percentile, wer
from botson.ears.room import SAMPLES_PER_MS, Room, RoomAcoustics
from botson.events import AudioEnded, AudioStarted, BargeIn, Event, EventBus

KINDS = ("quiet", "barge_in", "noise")
QUESTIONS = ("Tell me something nice.", "What do you think about that?", "Go on, tell me more.")
ANSWER_AFTER_CUT = "All right."
WARM_UP_REPLY = ("Hello, I am Botson. I like to talk with people about the weather, music and stories, "
                 "and I am happy to be here with you today.")


class OneReplyBackend:
    """A chat backend that answers every request with its current reply (the evaluation sets it per turn)."""

    name = "duplex-eval"
    context_tokens = 4096

    def __init__(self) -> None:
        self.reply = ANSWER_AFTER_CUT

    async def stream(self, messages: list[Any], schema: dict[str, Any] | None, max_tokens: int) -> AsyncIterator[str]:
        """The reply as the profile's JSON, a few characters at a time."""
        raw = json.dumps({"Sentiment": "happy", "Response": self.reply})
        for start in range(0, len(raw), 8):
            yield raw[start : start + 8]

    def close(self) -> None:
        """Nothing to free."""


@dataclass
class LoopTurn:
    """What happened in one evaluated turn (room-clock milliseconds)."""

    kind: str
    interrupted: bool
    onset_ms: float | None = None
    stopped_ms: float | None = None
    falters: int = 0
    detection_ms: float | None = None
    """The detector's speech needed: its onset to its verdict, in the mic's audio."""
    onset_lost_ms: float | None = None
    """The person's true onset to the detector's onset (what the canceller ate), milliseconds."""
    paused_ms: float | None = None
    """When the voice was told to pause in the burst that was the barge-in (room clock), milliseconds."""
    silent_at_onset_ms: float | None = None
    """How long the robot's voice had been silent at the speaker when the person began (None: it was sounding)."""
    paused_before_onset: bool = False
    """The voice was cut before the person's onset: it had paused on its own echo (a falter) and was still held
    when the person began, and the barge-in came on the person's speech (see the README: cuts before the onset)."""
    timeline: str = ""
    """The voice's events in a barge-in turn cut before the person's onset or not cut, room-clock ms against it."""
    said: str = ""
    heard: str = ""
    alone: str = ""
    """What the recogniser made of the same phrase in the same room without the robot."""
    linear_cut_db: float | None = None
    """The second canceller's (speex's) cut of the echo at the turn's end, median of its last 3 s, dB."""


@dataclass
class LoopRoom:
    """One robot in one simulated room, and what the evaluation watches on its bus."""

    fake: FakeSoundDevice
    room: Room
    robot: Any
    backend: OneReplyBackend
    events: list[Event] = field(default_factory=list)
    hook: Any = None
    """Called with every event of the current turn."""

    def hear(self, event: Event) -> None:
        """Keep the event; pass it to the current turn's hook."""
        self.events.append(event)
        if self.hook is not None:
            self.hook(event)


def build_room(gain: float, delay_ms: float, speaker_rate_hz: int, stt: SpeechToText, tts: Any,
               seed: int, engine: str = "webrtc+speex") -> LoopRoom:
    """A full-duplex robot whose real mic and speaker classes sit in a simulated room."""
    from botson.body.sim import SimBody
    from botson.brain.brain import Brain
    from botson.conversation.robot import Ears, Robot
    from botson.conversation.turns.choose import turn_taking_for
    from botson.ears import make_hearing
    from botson.ears.echo_reference import EchoReference
    from botson.ears.sources import SoundDeviceMic
    from botson.profile import load_profile
    from botson.voice.speakers import SoundDeviceSpeaker

    fake = FakeSoundDevice()
    fake.add_device("room mic", inputs=1, default_rate_hz=48000)
    fake.add_device("robot speaker", outputs=1, default_rate_hz=speaker_rate_hz, rates_hz=(speaker_rate_hz,))
    room = fake.place_in_room(Room(RoomAcoustics(delay_ms=delay_ms, gain=gain, seed=seed)))
    reference = EchoReference()
    config = Config(ears=EarsConfig(duplex="full", echo_cancel=engine, speculative_reply=False,  # type: ignore[arg-type]
                                    eager_transcribe=False))
    profile = load_profile("botson")
    hearing = make_hearing(config.ears, profile.end_silence_ms, source=SoundDeviceMic("room mic", backend=fake),
                           stt=stt, reference=reference, duplex=True)
    bus, backend = EventBus(), OneReplyBackend()
    robot = Robot(config, profile, Brain(profile, [backend]), tts,
                  SoundDeviceSpeaker("robot speaker", backend=fake, reference=reference),
                  SimBody(bus, seed=seed, time_scale=0.05), bus,
                  ears=Ears(hearing.source, hearing.endpointer, hearing.stt),
                  turn_taking=turn_taking_for(config, profile, hearing.source))
    loop_room = LoopRoom(fake, room, robot, backend)
    bus.listen(loop_room.hear)
    return loop_room


async def play_turn(lr: LoopRoom, kind: str, index: int, rng: np.random.Generator) -> LoopTurn:
    """One turn: the person asks, the robot replies; over the reply the person cuts in, a noise sounds, or nothing."""
    robot, loop = lr.robot, asyncio.get_running_loop()
    lr.backend.reply = reply_text(index) if kind != "warm-up" else WARM_UP_REPLY
    sound = _sound(kind, index)
    onset: dict[str, float] = {}
    mark = len(lr.events)

    def person_speaks() -> None:
        if "at" not in onset and sound is not None:
            onset["sounding_until"] = lr.room.sounding_until / SAMPLES_PER_MS  # the voice's last loud sample so far
            onset["at"] = lr.room.say(sound)

    def on_event(event: Event) -> None:
        if event.kind == "audio_started" and sound is not None and "scheduled" not in onset:
            onset["scheduled"] = 1.0
            loop.call_later(float(rng.uniform(0.8, 2.5)), person_speaks)

    lr.hook = on_event
    loop.call_later(0.2, lr.fake.speak_into, _question(index))
    try:
        result = await robot.hear_and_reply(no_speech_ms=8000)
    finally:
        lr.hook = None
    turn = _outcome(lr, kind, result, onset.get("at"), lr.events[mark:])
    if turn.timeline and result is not None:
        turn.timeline = f"heard {result.transcript!r}: {turn.timeline}"
    turn.linear_cut_db = getattr(robot.ears.source, "linear_cut_db", None)
    if "at" in onset and onset["sounding_until"] < onset["at"]:
        turn.silent_at_onset_ms = round(onset["at"] - onset["sounding_until"], 1)
    if result is not None and result.interrupted:
        lr.backend.reply = ANSWER_AFTER_CUT
        after = await robot.hear_and_reply(no_speech_ms=3000)
        turn.heard = after.transcript if after is not None else ""
    await asyncio.sleep(0.3)  # the echo's tail dies away
    return turn


AGAIN_PREFIXES = ("Also, ", "And then, ", "Besides, ", "What is more, ")


def reply_text(index: int) -> str:
    """Turn index's scripted reply: REPLIES in turn, each sentence reworded on later rounds ("Also, ...").

    The brain does not say a sentence it said in its recent replies (brain/repeats.py): a reply said again
    became a one-second "How nice!" that ended before the person's barge-in could be heard (seen as a miss)."""
    base, round_index = REPLIES[index % len(REPLIES)], index // len(REPLIES)
    if round_index == 0:
        return base
    prefix = AGAIN_PREFIXES[(round_index - 1) % len(AGAIN_PREFIXES)]
    parts = re.split(r"(?<=[.!?])\s+", base)
    return " ".join(prefix + (part if part.split("'")[0].split()[0] == "I" else part[:1].lower() + part[1:])
                    for part in parts)


def _sound(kind: str, index: int) -> Audio | None:
    """What sounds over the reply in a turn of this kind."""
    if kind == "barge_in":
        return person_phrase(index)
    if kind == "noise":
        return list(NOISES.values())[index % len(NOISES)]()
    return None


def _question(index: int) -> Audio:
    """The person's question that starts turn index (an espeak-ng voice at the speech level)."""
    from botson.ears.testset import trim_silence
    from botson.voice.tts import EspeakTTS

    return at_level(trim_silence(EspeakTTS("en-us", 165, 50).synthesize(QUESTIONS[index % len(QUESTIONS)])))


def _outcome(lr: LoopRoom, kind: str, result: Any, onset_ms: float | None, events: list[Event]) -> LoopTurn:
    """The turn's numbers from its result, the room and the events it emitted."""
    interrupted = bool(result is not None and result.interrupted)
    paused = sum(1 for e in events if e.kind == "voice_paused")
    turn = LoopTurn(kind, interrupted, onset_ms, lr.room.sounding_until / SAMPLES_PER_MS if interrupted else None,
                    falters=paused - (1 if interrupted else 0))
    barged = next((e for e in events if isinstance(e, BargeIn)), None)
    if barged is not None:
        turn.detection_ms = barged.detected_audio_ms - barged.audio_ms
        turn.onset_lost_ms = _onset_lost_ms(lr, barged, onset_ms)
        pauses = [e for e in events[: events.index(barged)] if e.kind == "voice_paused"]
        told_ms = pauses[-1].at_ms if pauses else barged.at_ms
        turn.paused_ms = told_ms - 1000.0 * lr.fake._room_start_s
    early = interrupted and turn.stopped_ms is not None and onset_ms is not None and turn.stopped_ms <= onset_ms
    if onset_ms is not None and kind == "barge_in" and (early or not interrupted):  # a cut before the onset, a miss
        turn.timeline = _timeline(lr, events, onset_ms)
    if early and barged is not None and onset_ms is not None:
        start_ms = 1000.0 * lr.fake._room_start_s
        turn.paused_before_onset = barged.at_ms - start_ms >= onset_ms and any(
            e.kind == "voice_paused" and e.at_ms - start_ms < onset_ms for e in events)
    return turn


TIMELINE_KINDS = ("audio_started", "audio_ended", "voice_paused", "voice_resumed", "barge_in", "reply_interrupted")


def _timeline(lr: LoopRoom, events: list[Event], onset_ms: float) -> str:
    """The voice's events of a turn as 'kind@ms' against the person's onset on the room's clock."""
    start_ms = 1000.0 * lr.fake._room_start_s
    parts = []
    for event in events:
        if event.kind in TIMELINE_KINDS:
            extra = f"(stopped={event.stopped})" if isinstance(event, AudioEnded) else ""
            extra = f"({event.text[:24]!r})" if isinstance(event, AudioStarted) else extra
            parts.append(f"{event.kind}{extra}@{event.at_ms - start_ms - onset_ms:+.0f}")
    return " ".join(parts)


def _alone(phrase: Audio, room: Room) -> Audio:
    """The phrase heard in the same room with the robot silent (today's half-duplex ears)."""
    quiet = Room(room.acoustics)
    quiet.say(phrase, 300.0)
    return Audio(quiet.hear(0, int((phrase.duration_ms + 600.0) * SAMPLES_PER_MS)), SPEECH_RATE_HZ)


def _onset_lost_ms(lr: LoopRoom, barged: BargeIn, onset_ms: float | None) -> float | None:
    """How far after the person's true onset the detector's onset lies (the canceller's bite), milliseconds."""
    stage = lr.robot.ears.source
    if onset_ms is None or not hasattr(stage, "frame_start_ms"):
        return None
    # the stage's last frame started at frame_start_ms (monotonic) and ends at position_ms (audio)
    onset_at_ms = stage.frame_start_ms - (stage.position_ms - FRAME_MS - barged.audio_ms)
    return round(onset_at_ms - (1000.0 * lr.fake._room_start_s + onset_ms), 1)


async def evaluate_condition(gain: float, delay_ms: float, plan: list[str], stt: SpeechToText, tts: Any,
                             speaker_rate_hz: int = 22050, seed: int = 1,
                             engine: str = "webrtc+speex") -> dict[str, Any]:
    """One room, a warm-up and the planned turns; the row of the table."""
    lr = build_room(gain, delay_ms, speaker_rate_hz, stt, tts, seed, engine)
    rng = np.random.default_rng(seed)
    turns = []
    try:
        await play_turn(lr, "warm-up", 0, rng)
        for index, kind in enumerate(plan):
            turn = await play_turn(lr, kind, index, rng)
            if kind == "barge_in":
                turn.said = INTERRUPTIONS[index % len(INTERRUPTIONS)]
                turn.alone = await asyncio.to_thread(stt.transcribe, _alone(person_phrase(index), lr.room))
            turns.append(turn)
            print(f"botson eval duplex: turn {index + 1}/{len(plan)} {kind}: {_progress(turn)}", file=sys.stderr,
                  flush=True)
    finally:
        await lr.robot.close()
    return {"echo_cancel": engine, **summarise(gain, delay_ms, speaker_rate_hz, turns)}


def _progress(turn: LoopTurn) -> str:
    """One turn's outcome in a few words (progress on stderr: a real-time run is long)."""
    speex = "" if turn.linear_cut_db is None else f" (speex cuts {turn.linear_cut_db:.1f} dB)"
    if not turn.interrupted:
        timeline = f", events vs onset: {turn.timeline}" if turn.timeline else ""
        return f"not cut, {turn.falters} falters{speex}{timeline}"
    reaction = "-" if turn.onset_ms is None or turn.stopped_ms is None else f"{turn.stopped_ms - turn.onset_ms:.0f}"
    silent = "" if turn.silent_at_onset_ms is None else f", voice silent {turn.silent_at_onset_ms:.0f} ms at the onset"
    timeline = f", events vs onset: {turn.timeline}" if turn.timeline else ""
    return f"cut, reaction {reaction} ms{silent}, heard {turn.heard!r}{timeline}{speex}"


def summarise(gain: float, delay_ms: float, speaker_rate_hz: int, turns: list[LoopTurn]) -> dict[str, Any]:
    """The counts and medians of one condition's turns."""
    barge = [t for t in turns if t.kind == "barge_in"]
    hits = [t for t in barge if t.interrupted and t.onset_ms is not None and t.stopped_ms is not None
            and t.stopped_ms > t.onset_ms]
    held = [t for t in barge if t.paused_before_onset]  # caught, but the voice had faltered just before
    heard = hits + held
    reactions = [t.stopped_ms - t.onset_ms for t in hits]  # type: ignore[operator]
    lost = [t.onset_lost_ms for t in hits if t.onset_lost_ms is not None]
    return {
        "gain": gain, "delay_ms": delay_ms, "speaker_rate_hz": speaker_rate_hz,
        "barge_ins": len(barge), "missed_barge_ins": len(barge) - len(heard),
        "paused_before_onset": len(held),
        "reaction_median_ms": percentile(reactions, 50), "reaction_p95_ms": percentile(reactions, 95),
        "onset_lost_median_ms": percentile(lost, 50),
        "onset_to_pause_median_ms": percentile([t.paused_ms - t.onset_ms - t.onset_lost_ms for t in hits  # type: ignore[operator]
                                                if t.paused_ms is not None and t.onset_lost_ms is not None], 50),
        "pause_to_silent_median_ms": percentile([t.stopped_ms - t.paused_ms for t in hits  # type: ignore[operator]
                                                 if t.paused_ms is not None], 50),
        "detection_median_ms": percentile([t.detection_ms for t in hits if t.detection_ms is not None], 50),
        "quiet_turns": sum(t.kind == "quiet" for t in turns),
        "self_interruptions": sum(t.interrupted for t in turns if t.kind == "quiet")
        + sum(1 for t in barge if t.interrupted and t not in heard),
        "noise_turns": sum(t.kind == "noise" for t in turns),
        "false_stops": sum(t.interrupted for t in turns if t.kind == "noise"),
        "falters": sum(t.falters for t in turns if t.kind != "barge_in") + len(held),
        # quiet turns only: in the others the person's voice over the echo (kept whole by speex) is in the median
        "speex_cut_median_db": percentile([t.linear_cut_db for t in turns if t.linear_cut_db is not None
                                           and t.kind == "quiet"], 50),
        "onset_in_silence": sum(1 for t in barge if t.silent_at_onset_ms is not None),
        "wer_while_robot_talks": round(wer([(t.said, t.heard) for t in heard]), 3) if heard else None,
        "wer_without_echo": round(wer([(t.said, t.alone) for t in heard]), 3) if heard else None,
        "heard": [t.heard for t in heard],
    }


def median_rows(runs: list[list[dict[str, Any]]], heard_key: str = "heard") -> list[dict[str, Any]]:
    """Per condition, the median of every number over the runs (counts too), with the runs kept."""
    rows = []
    for per_run in zip(*runs, strict=True):
        row: dict[str, Any] = {}
        for key, value in per_run[0].items():
            values = [r[key] for r in per_run if isinstance(r[key], int | float)]
            row[key] = statistics.median(values) if len(values) == len(per_run) and values else value
        row["runs"] = len(per_run)
        row[heard_key] = [h for r in per_run for h in r[heard_key]]
        rows.append(row)
    return rows


def plan_turns(barge_ins: int, quiet: int, noises: int) -> list[str]:
    """The turn kinds in a fixed interleaved order."""
    kinds = ["barge_in"] * barge_ins + ["quiet"] * quiet + ["noise"] * noises
    order = np.random.default_rng(0).permutation(len(kinds))
    return [kinds[i] for i in order]


def loop_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    keys = ["echo_cancel", "gain", "delay_ms", "speaker_rate_hz", "runs", "barge_ins", "missed_barge_ins", "reaction_median_ms",
            "reaction_p95_ms", "onset_lost_median_ms", "onset_to_pause_median_ms", "pause_to_silent_median_ms",
            "detection_median_ms", "self_interruptions", "false_stops",
            "falters", "paused_before_onset", "speex_cut_median_db", "wer_while_robot_talks"]
    lines = ["| " + " | ".join(k.replace("_", " ") for k in keys) + " |", "|" + "---|" * len(keys)]
    for row in rows:
        cells = ["-" if row.get(k) is None else f"{row[k]:.0f}" if isinstance(row[k], float) and abs(row[k]) >= 10
                 else str(row[k]) for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)

