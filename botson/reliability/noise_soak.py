"""`botson soak --noise-minutes M`: the hands-free robot in continuous noise; false turns, missed words, memory, latency.

The mic and the speaker are fake sounddevice devices in one simulated room
(botson.ears.room): the mic hears pink noise without a break, the robot's own
voice through the room, and every gap_s the person saying one of the
benchmark's utterances over the noise (snr_db above it). The robot runs its
real hands-free loop (`botson run --trigger hands-free`: VAD, endpointer,
whisper, the reference model, a real voice). Judged from the record: a turn
whose speech started outside every utterance of the person is a false turn
(the robot answered the noise); an utterance no turn started in was missed.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import sqlite3
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, float_to_int16
from botson.bench.utterances import ensure_bench_utterances, load_utterance
from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.ears.room import Room, RoomAcoustics
from botson.ears.sources import SoundDeviceMic
from botson.ears.testset import pink_noise
from botson.process_memory import memory_snapshot, where_memory_went
from botson.reliability.rig import Rig, start_rig
from botson.reliability.soak import process_stats, spread_ms
from botson.trigger.triggers import HandsFreeTrigger
from botson.voice.speakers import SoundDeviceSpeaker

NOISE_CHUNK_MS = 5000
"""Noise is mixed into the room this much at a time, milliseconds."""
AHEAD_MS = 3000
"""Noise and the person's next utterance are placed this far ahead of what the mic has heard."""
ONSET_SLACK_MS = 1500
"""A turn's speech may be detected this long after the utterance ended (the VAD's start, the queue) and count."""
FIRST_WORDS_MS = 2000
"""The person first speaks this long after the start."""
WATCH_S = 0.25
"""How often the soak tops up the room and samples the process, seconds."""


def speech_rms(audio: Audio) -> float:
    """RMS of the speech in an utterance (frames above a twentieth of its peak), in int16 units."""
    samples = audio.samples.astype(np.float64)
    loud = samples[np.abs(samples) > np.abs(samples).max() / 20]
    return float(np.sqrt(np.mean(loud**2))) if len(loud) else 0.0


@dataclass
class NoisyRoom:
    """The room's sound, kept ahead of the mic: unbroken pink noise and the person's scheduled utterances."""

    room: Room
    utterances: list[Audio]
    noise_rms: float
    gap_ms: float
    rng: np.random.Generator
    monotonic_offset_ms: float
    """now_ms of the room's sample 0."""
    noise_until_ms: float = 0.0
    next_words_ms: float = FIRST_WORDS_MS
    said: list[tuple[float, float]] = field(default_factory=list)
    """(start, end) of each utterance the person said, on the events' clock (now_ms)."""

    def keep_ahead(self, until_ms: float) -> None:
        """Noise up to AHEAD_MS past what the mic heard; the next utterance once it is that close (none after until_ms)."""
        heard_ms = self.room.heard_until * 1000 / SPEECH_RATE_HZ
        while self.noise_until_ms < heard_ms + AHEAD_MS:
            count = NOISE_CHUNK_MS * SPEECH_RATE_HZ // 1000
            noise = pink_noise(count, self.rng) * self.noise_rms / 32768.0
            self.room.say(Audio(float_to_int16(noise), SPEECH_RATE_HZ), at_ms=self.noise_until_ms)
            self.noise_until_ms += NOISE_CHUNK_MS
        if self.next_words_ms < min(heard_ms + AHEAD_MS, until_ms):
            words = self.utterances[len(self.said) % len(self.utterances)]
            self.room.say(words, at_ms=self.next_words_ms)
            start_ms = self.monotonic_offset_ms + self.next_words_ms
            self.said.append((start_ms, start_ms + words.duration_ms))
            self.next_words_ms += max(self.gap_ms, words.duration_ms + 1000)


async def run_noise_soak(minutes: float, snr_db: float = 10.0, gap_s: float = 15.0, quiet_s: float = 20.0,
                         voice: str = "profile", seed: int = 1, folder: Path | None = None) -> dict[str, Any]:
    """Run the hands-free robot for `minutes` of continuous noise; the report `botson soak --noise-minutes` prints."""
    if minutes <= 0 or gap_s <= 0:
        raise ValueError(f"noise minutes {minutes} / gap {gap_s} s: both must be above 0")
    work = Path(folder or tempfile.mkdtemp(prefix="botson-noise-soak-"))
    bench = ensure_bench_utterances()
    texts, utterances = [text for text, _ in bench], [load_utterance(path) for _, path in bench]
    fake = FakeSoundDevice()
    fake.add_device("room mic", inputs=1)
    fake.add_device("room speaker", outputs=1)
    rig = await start_rig(work, voice=voice, audio=True, source=SoundDeviceMic("room mic", backend=fake),
                          overrides={"record.path": str(work / "noise.sqlite")})
    rig.robot.speaker = SoundDeviceSpeaker("room speaker", backend=fake)
    room = fake.place_in_room(Room(RoomAcoustics(noise_db=-100.0, seed=seed)))
    now_s = time.monotonic()
    noise_rms = float(np.mean([speech_rms(u) for u in utterances])) / 10 ** (snr_db / 20)
    noisy = NoisyRoom(room, utterances, noise_rms, gap_s * 1000, np.random.default_rng(seed),
                      1000 * (now_s - fake.room_index(now_s) / SPEECH_RATE_HZ))
    stats = {"start": process_stats()}
    memory: dict[str, dict[str, Any]] = {}
    started_s = time.monotonic()
    rss_mb: list[float] = []
    try:
        rss_mb = await _listen_for(rig, noisy, minutes * 60, quiet_s, stats, memory)
    finally:
        stats["end"], memory["end"] = process_stats(), memory_snapshot()
        await rig.close()
    report = judge(rig.recorder.path, noisy.said, [texts[i % len(texts)] for i in range(len(noisy.said))])
    return {"minutes": minutes, "snr_db": snr_db, "noise_dbfs": round(20 * np.log10(noise_rms / 32768), 1),
            **report, **_stats_fields(stats), "rss_mb_each_tenth": rss_mb,
            "memory": where_memory_went(memory.get("after_warmup", {}), memory["end"], rig.robot.malloc_trim),
            "seconds": round(time.monotonic() - started_s, 1), "record": str(rig.recorder.path)}


async def _listen_for(rig: Rig, noisy: NoisyRoom, seconds: float, quiet_s: float,
                      stats: dict[str, dict[str, float]], memory: dict[str, dict[str, Any]]) -> list[float]:
    """The hands-free loop for `seconds` while the room is kept ahead; resident MB at the start of each tenth.

    The warm-up stats (and memory snapshot) are the second sample's (after the first tenth)."""
    trigger = HandsFreeTrigger(quiet_s)
    loop = asyncio.get_running_loop()
    noisy.keep_ahead(seconds * 1000)
    running = asyncio.create_task(rig.robot.run(trigger))
    start_s, rss_mb = loop.time(), list[float]()
    try:
        while (elapsed_s := loop.time() - start_s) < seconds and not running.done():
            noisy.keep_ahead(seconds * 1000 - 4000)  # the last words leave time for their answer
            rig.events.clear()  # the soak keeps no history of its own, nor do its model servers
            rig.server.requests.clear()
            if rig.backup:
                rig.backup.requests.clear()
            if elapsed_s >= seconds * len(rss_mb) / 10:
                sample = process_stats()
                rss_mb.append(sample["rss_mb"])
                if len(rss_mb) == 2:
                    stats["after_warmup"], memory["after_warmup"] = sample, memory_snapshot()
            await asyncio.sleep(WATCH_S)
    finally:
        trigger.close()
        running.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await running
    if running.done() and not running.cancelled() and running.exception() is not None:
        raise running.exception()  # type: ignore[misc]
    return rss_mb


def words_of(text: str) -> list[str]:
    """Lower-case words without punctuation."""
    return re.findall(r"[a-z0-9']+", text.lower())


def word_recall(said: str, heard: str) -> float:
    """Share of the words said that the transcript has (each counted once): a clipped start loses some."""
    wanted, got = words_of(said), set(words_of(heard))
    return sum(w in got for w in wanted) / len(wanted) if wanted else 1.0


def judge(record: Path, said: list[tuple[float, float]], texts: list[str]) -> dict[str, Any]:
    """False turns, missed utterances and first audio, from the record's speech_started events and turns.

    Every turn the robot began hearing counts, finished or cut off by the end of the run (kept as interrupted)."""
    with contextlib.closing(sqlite3.connect(record)) as db:
        rows = db.execute(
            "SELECT MAX(e.at_ms), t.transcript, json_extract(t.timings, '$.first_audio') FROM events e "
            "LEFT JOIN turns t ON t.conversation_id = e.conversation_id AND t.turn = e.turn "
            "WHERE e.kind = 'speech_started' GROUP BY e.conversation_id, e.turn ORDER BY MIN(e.id)").fetchall()
    answered: set[int] = set()
    false_turns: list[str] = []
    first_audio: list[float] = []
    recalls: list[float] = []
    for onset_ms, transcript, first_audio_ms in rows:
        match = next((i for i, (start, end) in enumerate(said) if start - 200 <= onset_ms <= end + ONSET_SLACK_MS),
                     None)
        if match is None:
            false_turns.append(transcript if transcript is not None else "(cut off by the end of the run)")
            continue
        if first_audio_ms is not None:
            answered.add(match)
            first_audio.append(float(first_audio_ms))
            recalls.append(word_recall(texts[match], transcript or ""))
    return {"utterances": len(said), "answered": len(answered), "missed": len(said) - len(answered),
            "turns": len(rows), "false_turns": len(false_turns), "false_turn_transcripts": false_turns[:10],
            "words_heard_pct": round(100 * float(np.mean(recalls)), 1) if recalls else None,
            "first_audio_ms": spread_ms(first_audio)}


def _stats_fields(stats: dict[str, dict[str, float]]) -> dict[str, float]:
    """Memory, descriptors and threads at the start, after the warm-up tenth and at the end."""
    start, end = stats["start"], stats["end"]
    warm = stats.get("after_warmup", start)
    return {"rss_mb_start": start["rss_mb"], "rss_mb_after_warmup": warm["rss_mb"], "rss_mb_end": end["rss_mb"],
            "rss_growth_after_warmup_mb": round(end["rss_mb"] - warm["rss_mb"], 1),
            "open_fds_start": start["fds"], "open_fds_end": end["fds"],
            "threads_start": start["threads"], "threads_end": end["threads"]}
