"""Double talk: how much of the person an echo canceller keeps while the robot talks over them, in dB.

Two cancellers of one engine hear the same room and the same reference, turn after turn;
in the barge-in turns one of them also hears the person (the robot does not stop). The
difference of their outputs is what the canceller let through of the person; against the
person alone at the mic, in dB (0: intact), over the first 100 ms of the words, 100-300 ms,
and from 300 ms to the end of the robot's reply. Echo removed: over the quiet turns, after
the canceller's first CONVERGE_MS of robot speech in each. `botson eval duplex --double-talk`.
"""

from __future__ import annotations

import statistics
from typing import Any

import numpy as np

from botson.ears.duplex_script import Turn, scripted_turn
from botson.ears.echo import CONVERGE_MS, EchoCanceller, echo_canceller
from botson.ears.room import SAMPLES_PER_MS, Room, RoomAcoustics
from botson.errors import ConfigError

WINDOWS_MS = ((0, 100), (100, 300), (300, None))
"""Stretches of the person's words, from their onset (None: to the end of the robot's reply), milliseconds."""
STEP = 320
"""Samples a canceller is given at a time (one 20 ms mic frame)."""


def level_db(samples: np.ndarray) -> float:
    """RMS level, dBFS (-120 for silence)."""
    mean = float(np.mean(samples.astype(np.float64) ** 2)) if len(samples) else 0.0
    return 10 * float(np.log10(mean / 32768.0**2 + 1e-12))


def _cancel(canceller: EchoCanceller, mic: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The canceller's output over a whole turn, frame by frame."""
    return np.concatenate([canceller.process(mic[at : at + STEP], reference[at : at + STEP])
                           for at in range(0, len(mic), STEP)]).astype(np.float64)


def _render(turn: Turn, acoustics: RoomAcoustics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The turn's reference, the mic without the person, and the person alone at the mic (whole frames)."""
    count = int(turn.duration_ms * SAMPLES_PER_MS) // STEP * STEP
    reference = np.zeros(count, np.int16)
    start = int(turn.reply_at_ms * SAMPLES_PER_MS)
    reply = turn.reply.samples[: max(0, count - start)]
    reference[start : start + len(reply)] = reply
    room = Room(acoustics)
    room.play(reference, 0)
    person = np.zeros(count)
    if turn.person is not None:
        alone = Room(RoomAcoustics(delay_ms=acoustics.delay_ms, gain=acoustics.gain, seed=acoustics.seed,
                                   noise_db=-150.0))
        alone.say(turn.person, turn.person_at_ms)
        person = alone.hear(0, count).astype(np.float64)
    return reference, room.hear(0, count), person


def double_talk(engine: str, gain: float, delay_ms: float, turns: int, seed: int) -> dict[str, Any]:
    """One engine in one room over `turns` quiet and `turns` barge-in turns: person kept and echo removed, dB."""
    if engine not in ("webrtc", "speex"):
        raise ConfigError(f"botson eval duplex --double-talk: engine {engine!r}: allowed values are webrtc, speex")
    pair = [echo_canceller(engine)[0], echo_canceller(engine)[0]]
    if None in pair:
        raise ConfigError(f"botson eval duplex --double-talk: {echo_canceller(engine)[1]}")
    with_person, without = pair
    assert with_person is not None and without is not None
    acoustics = RoomAcoustics(delay_ms=delay_ms, gain=gain, seed=seed)
    rng = np.random.default_rng(seed)
    kept: list[list[float]] = [[] for _ in WINDOWS_MS]
    removed: list[float] = []
    for index in range(turns):
        for turn in (scripted_turn(index, False, rng), scripted_turn(index, True, rng)):
            reference, mic, person = _render(turn, acoustics)
            heard = np.clip(mic + person, -32768, 32767).astype(np.int16)
            alone = _cancel(without, mic, reference)
            difference = _cancel(with_person, heard, reference) - alone
            reply_end = int((turn.reply_at_ms + turn.reply.duration_ms) * SAMPLES_PER_MS)
            if turn.person is None:
                settled = slice(int((turn.reply_at_ms + CONVERGE_MS) * SAMPLES_PER_MS), reply_end)
                removed.append(level_db(mic[settled]) - level_db(alone[settled]))
                continue
            onset = int(turn.person_at_ms * SAMPLES_PER_MS)
            for column, (lo_ms, hi_ms) in enumerate(WINDOWS_MS):
                hi = reply_end if hi_ms is None else onset + hi_ms * SAMPLES_PER_MS
                window = slice(onset + lo_ms * SAMPLES_PER_MS, min(hi, onset + len(turn.person.samples)))
                kept[column].append(level_db(difference[window]) - level_db(person[window]))
    return _row(engine, gain, delay_ms, turns, seed, kept, removed)


def _row(engine: str, gain: float, delay_ms: float, turns: int, seed: int, kept: list[list[float]],
         removed: list[float]) -> dict[str, Any]:
    """Medians (and the worst turn) of the person kept per window, and of the echo removed."""
    row: dict[str, Any] = {"engine": engine, "gain": gain, "delay_ms": delay_ms, "turns": turns, "seed": seed,
                           "echo_removed_db": round(statistics.median(removed), 1)}
    for (lo_ms, hi_ms), values in zip(WINDOWS_MS, kept, strict=True):
        name = f"person_kept_{lo_ms}_{hi_ms if hi_ms is not None else 'end'}_ms"
        row[f"{name}_db"] = round(statistics.median(values), 1)
        row[f"{name}_worst_db"] = round(min(values), 1)
    return row


def double_talk_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    keys = [k for k in rows[0] if k != "seed"]
    lines = ["| " + " | ".join(k.replace("_", " ") for k in keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)
