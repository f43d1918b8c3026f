"""Speakers: the recording speaker keeps honest time and can be stopped; a missing device is clear."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import numpy as np
import pytest

from botson.audio import Audio, read_wav
from botson.config import VoiceConfig
from botson.errors import DeviceError
from botson.voice.speakers import RecordingSpeaker, SoundDeviceSpeaker, make_speaker


def _tone(duration_ms: float, rate_hz: int = 22050) -> Audio:
    """A 440 Hz tone."""
    t = np.arange(int(rate_hz * duration_ms / 1000)) / rate_hz
    return Audio((8000 * np.sin(2 * np.pi * 440 * t)).astype(np.int16), rate_hz)


async def test_recording_speaker_takes_real_time_and_calls_on_start() -> None:
    speaker = RecordingSpeaker(realtime=True)
    started: list[float] = []
    begin_s = time.monotonic()
    finished = await speaker.play(_tone(400), on_start=lambda: started.append(time.monotonic()))
    assert finished
    assert time.monotonic() - begin_s >= 0.35
    assert len(started) == 1 and started[0] - begin_s < 0.35, "on_start comes at the start, not after the tone"
    assert len(speaker.played()) == 1 and speaker.played()[0].duration_ms == pytest.approx(400, abs=1)


async def test_stop_mid_sentence_keeps_only_what_played() -> None:
    speaker = RecordingSpeaker(realtime=True)
    task = asyncio.create_task(speaker.play(_tone(3000)))
    await asyncio.sleep(0.3)
    speaker.stop()
    finished = await asyncio.wait_for(task, timeout=2)
    assert not finished
    assert 200 <= speaker.played()[0].duration_ms <= 1500


async def test_empty_audio_plays_nothing() -> None:
    speaker = RecordingSpeaker(realtime=False)
    calls: list[int] = []
    assert await speaker.play(Audio.silence(0), on_start=lambda: calls.append(1))
    assert calls == [] and speaker.played() == []


async def test_save_writes_everything_played(tmp_path: Path) -> None:
    speaker = RecordingSpeaker(realtime=False)
    await speaker.play(_tone(300))
    await speaker.play(_tone(200, rate_hz=16000))
    audio = read_wav(speaker.save(tmp_path / "out.wav"), rate_hz=None)
    assert audio.sample_rate_hz == 22050
    assert audio.duration_ms == pytest.approx(500, abs=5)


def test_missing_speaker_names_the_device() -> None:
    with pytest.raises(DeviceError, match="no-such-speaker"):
        SoundDeviceSpeaker("no-such-speaker")


def test_make_speaker_records_when_asked() -> None:
    assert isinstance(make_speaker(VoiceConfig(speaker="none")), RecordingSpeaker)
