"""One output stream per conversation: the feed its callback drains, and the speaker over the fake device."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.echo_reference import EchoReference
from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.errors import DeviceError
from botson.voice.output_feed import OutputFeed, Playback
from botson.voice.speakers import FADE_MS, SoundDeviceSpeaker

RATE_HZ = 16000
BLOCK = RATE_HZ // 50


def _tone(duration_ms: float, rate_hz: int = RATE_HZ, level: int = 8000) -> Audio:
    """A 440 Hz tone."""
    t = np.arange(int(rate_hz * duration_ms / 1000)) / rate_hz
    return Audio((level * np.sin(2 * np.pi * 440 * t)).astype(np.int16), rate_hz)


def _onsets(samples: np.ndarray) -> list[int]:
    """Sample indexes where a sound starts after at least 10 ms of silence."""
    loud = np.flatnonzero(np.abs(samples) > 1)
    return [int(i) for k, i in enumerate(loud) if k == 0 or i - loud[k - 1] > RATE_HZ // 100]


def test_feed_plays_back_to_back_then_silence_and_tells_where() -> None:
    feed = OutputFeed(RATE_HZ, FADE_MS)
    first, second = Playback(np.full(100, 7, np.int16)), Playback(np.full(150, 9, np.int16))
    assert feed.add(first) and feed.add(second)
    out = np.empty(BLOCK, np.int16)
    events = feed.fill(out)
    assert [(e.kind, e.playback, e.offset) for e in events] == [
        ("started", first, 0), ("done", first, 100), ("started", second, 100), ("done", second, 250)]
    assert (out[:100] == 7).all() and (out[100:250] == 9).all() and not out[250:].any()
    assert feed.fill(out) == [] and not out.any() and feed.idle_samples == 2 * BLOCK - 250


def test_feed_stop_fades_what_plays_drops_the_queue_and_counts_only_full_level() -> None:
    feed = OutputFeed(RATE_HZ, FADE_MS)
    playing, queued = Playback(_tone(1000).samples), Playback(_tone(500).samples)
    feed.add(playing)
    feed.add(queued)
    out = np.empty(BLOCK, np.int16)
    feed.fill(out)
    feed.stop()
    events = feed.fill(out)
    fade = RATE_HZ * FADE_MS // 1000
    assert [(e.kind, e.playback) for e in events] == [("stopped", playing), ("stopped", queued)]
    assert playing.sent == BLOCK and queued.sent == 0, "the fade is not counted as heard"
    assert np.abs(out[fade // 2 : fade]).max() < np.abs(playing.samples[BLOCK : BLOCK + fade]).max()
    assert feed.fill(out) == [] and not out.any()
    feed.stop()  # nothing playing: nothing to stop, the next playback plays whole
    late = Playback(np.full(10, 3, np.int16))
    feed.add(late)
    assert [e.kind for e in feed.fill(out)] == ["started", "done"]


def test_feed_cancel_takes_a_queued_playback_off_and_idle_close_refuses_more() -> None:
    feed = OutputFeed(RATE_HZ, FADE_MS)
    kept, dropped = Playback(np.full(10, 1, np.int16)), Playback(np.full(10, 2, np.int16))
    feed.add(kept)
    feed.add(dropped)
    feed.cancel(dropped)
    out = np.empty(BLOCK, np.int16)
    assert [e.playback for e in feed.fill(out)] == [kept, kept]
    assert not feed.close_if_idle(BLOCK) and feed.close_if_idle(BLOCK - 10)
    assert not feed.add(Playback(np.full(10, 1, np.int16)))


@pytest.fixture
def fake() -> FakeSoundDevice:
    """One 16 kHz speaker (no resampling: its output and the reference compare sample by sample)."""
    backend = FakeSoundDevice()
    backend.add_device("Speaker", outputs=1, rates_hz=(RATE_HZ,), default_rate_hz=RATE_HZ)
    return backend


async def test_one_stream_for_many_playbacks_and_the_reference_offset_never_moves(fake: FakeSoundDevice) -> None:
    reference = EchoReference()
    speaker = SoundDeviceSpeaker("Speaker", backend=fake, reference=reference)
    try:
        for duration_ms in (300, 200, 250):
            assert await speaker.play(_tone(duration_ms))
            await asyncio.sleep(0.05)  # the voice's gap between replies: the stream plays silence
        assert fake.streams_started() == 1 and speaker.streams_opened == 1 and speaker.stream_open
        played = fake.played()[0].samples
        device = _onsets(played)
        # from 200 ms before the stream's start (the callback may write a block more meanwhile) to the end
        pad = SPEECH_RATE_HZ // 5
        start_ms = reference.written_until_ms - (len(played) + pad) * 1000 / SPEECH_RATE_HZ
        timeline = _onsets(reference.read(start_ms, len(played) + 2 * pad))
        assert len(device) == len(timeline) == 3
        assert len({t - d for d, t in zip(device, timeline, strict=True)}) == 1, (device, timeline)
    finally:
        speaker.close()
    assert not speaker.stream_open


async def test_stop_fades_and_played_s_is_what_went_out_at_full_level(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("Speaker", backend=fake)
    try:
        task = asyncio.create_task(speaker.play(_tone(3000)))
        await asyncio.sleep(0.3)
        speaker.stop()
        assert await asyncio.wait_for(task, timeout=3) is False
        played = fake.played()[0].samples
        loud = np.flatnonzero(np.abs(played) > 1)
        full = round(speaker.played_s * RATE_HZ)
        assert 0.2 * RATE_HZ <= full <= 1.5 * RATE_HZ and full % BLOCK == 0
        assert loud[-1] + 1 - loud[0] <= full + RATE_HZ * FADE_MS // 1000, "at most the fade after what was counted"
        tail = played[loud[0] + full : loud[-1] + 1]
        assert np.abs(tail[-20:]).max() < 0.1 * np.abs(tail[:20]).max(), "a fade, not a click"
        assert await speaker.play(_tone(100)) and speaker.streams_opened == 1
    finally:
        speaker.close()


async def test_an_idle_stream_closes_and_the_next_playback_opens_one(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("Speaker", backend=fake, idle_close_s=0.1)
    try:
        assert await speaker.play(_tone(100))
        for _ in range(200):
            if not speaker.stream_open:
                break
            await asyncio.sleep(0.02)
        assert not speaker.stream_open
        assert await speaker.play(_tone(100)) and fake.streams_started() == 2
    finally:
        speaker.close()


async def test_a_device_gone_mid_reply_is_one_error_and_a_new_stream_once_back(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("Speaker", backend=fake)
    try:
        task = asyncio.create_task(speaker.play(_tone(3000)))
        await asyncio.sleep(0.3)
        fake.unplug("Speaker")
        with pytest.raises(DeviceError, match="went away mid-playback"):
            await asyncio.wait_for(task, timeout=5)
        with pytest.raises(DeviceError, match="Speaker"):
            await speaker.play(_tone(100))
        fake.replug("Speaker")
        assert await speaker.play(_tone(100)) and speaker.streams_opened == 2
    finally:
        speaker.close()


async def test_closing_the_speaker_mid_reply_stops_it_without_a_device_error(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("Speaker", backend=fake)
    task = asyncio.create_task(speaker.play(_tone(3000)))
    for _ in range(200):
        if speaker.stream_open:
            break
        await asyncio.sleep(0.01)
    await asyncio.sleep(0.1)
    speaker.close()
    assert await asyncio.wait_for(task, timeout=5) is False
