"""Speaker and mic on the fake sounddevice backend: rates, names, indexes, stop, a device unplugged."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.endpoint import Endpointer, WebrtcVad
from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.ears.sources import SoundDeviceMic
from botson.errors import DeviceError
from botson.events import Event, StageError
from botson.voice.speakers import SoundDeviceSpeaker
from botson.voice.speech import SentenceVoice
from botson.voice.tts import EspeakTTS


def _tone(duration_ms: float, rate_hz: int = 22050) -> Audio:
    """A 440 Hz tone."""
    t = np.arange(int(rate_hz * duration_ms / 1000)) / rate_hz
    return Audio((8000 * np.sin(2 * np.pi * 440 * t)).astype(np.int16), rate_hz)


def _sounding_ms(audio: Audio) -> float:
    """From the first to the last non-silent sample of what a stream played (it plays silence between)."""
    loud = np.flatnonzero(np.abs(audio.samples) > 1)
    return 0.0 if not len(loud) else (loud[-1] + 1 - loud[0]) * 1000 / audio.sample_rate_hz


@pytest.fixture
def fake() -> FakeSoundDevice:
    """A machine with one USB speaker (48 kHz only), a headset and a USB mic (48 kHz only)."""
    backend = FakeSoundDevice()
    backend.add_device("USB Speaker", outputs=2, rates_hz=(48000,))
    backend.add_device("Headset", inputs=1, outputs=2)
    backend.add_device("USB Mic", inputs=1, rates_hz=(44100, 48000), default_rate_hz=48000)
    return backend


async def test_speaker_resamples_when_the_device_refuses_the_rate(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("USB Speaker", backend=fake)
    started: list[int] = []
    assert await speaker.play(_tone(300), on_start=lambda: started.append(1))
    played = fake.played()[0]
    assert played.sample_rate_hz == 48000 and started == [1]
    assert 295 <= _sounding_ms(played) <= 305


async def test_speaker_by_index_and_missing_name(fake: FakeSoundDevice) -> None:
    assert await SoundDeviceSpeaker("1", backend=fake).play(_tone(100))
    assert fake.played()[0].sample_rate_hz == 22050
    with pytest.raises(DeviceError, match="'Hifi'.*USB Speaker; 1: Headset"):
        SoundDeviceSpeaker("Hifi", backend=fake)
    with pytest.raises(DeviceError, match="output device '2'"):
        SoundDeviceSpeaker("2", backend=fake)


async def test_speaker_stops_mid_sentence(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("Headset", backend=fake)
    task = asyncio.create_task(speaker.play(_tone(3000)))
    await asyncio.sleep(0.3)
    speaker.stop()
    assert await asyncio.wait_for(task, timeout=3) is False
    assert _sounding_ms(fake.played()[0]) < 1500


async def test_device_unplugged_mid_playback_is_a_clear_error(fake: FakeSoundDevice) -> None:
    speaker = SoundDeviceSpeaker("Headset", backend=fake)
    task = asyncio.create_task(speaker.play(_tone(3000)))
    await asyncio.sleep(0.3)
    fake.unplug("Headset")
    with pytest.raises(DeviceError, match="went away mid-playback"):
        await asyncio.wait_for(task, timeout=3)


async def test_voice_goes_on_when_the_speaker_vanishes(fake: FakeSoundDevice) -> None:
    events: list[Event] = []
    voice = SentenceVoice(EspeakTTS(), SoundDeviceSpeaker("Headset", backend=fake), events.append)
    task = asyncio.create_task(voice.say("This is a long first sentence to say. And a second one follows."))
    await asyncio.sleep(0.4)
    fake.unplug("Headset")
    report = await asyncio.wait_for(task, timeout=5)
    assert report.stopped
    assert any(isinstance(e, StageError) and "went away" in e.message for e in events)


async def test_mic_at_48k_delivers_16k_frames_the_endpointer_hears(fake: FakeSoundDevice) -> None:
    speech = EspeakTTS().synthesize("Hello robot, how are you today?")
    fake.speak_into(Audio.concat([Audio.silence(500, 48000), speech.resampled(48000), Audio.silence(1000, 48000)]))
    mic = SoundDeviceMic("USB Mic", backend=fake)
    assert mic.rate_hz == 48000
    endpointer = Endpointer(WebrtcVad(2), 500, 150, 10000, 4000, 300)
    utterance = await asyncio.wait_for(endpointer.listen(mic, lambda _e: None), timeout=10)
    mic.close()
    assert utterance is not None and utterance.audio.sample_rate_hz == SPEECH_RATE_HZ
    assert abs(utterance.start_audio_ms - 500) < 200
    assert abs(utterance.end_audio_ms - (500 + speech.duration_ms)) < 300


async def test_mic_unplugged_is_a_clear_error(fake: FakeSoundDevice) -> None:
    mic = SoundDeviceMic("Headset", backend=fake)
    frames = mic.frames()
    await asyncio.wait_for(frames.__anext__(), timeout=2)
    fake.unplug("Headset")
    with pytest.raises(DeviceError, match="stopped delivering"):
        for _ in range(200):
            await asyncio.wait_for(frames.__anext__(), timeout=5)
    mic.close()


def test_no_mic_at_all_names_the_fix() -> None:
    with pytest.raises(DeviceError, match="--wav"):
        SoundDeviceMic("default", backend=FakeSoundDevice())
