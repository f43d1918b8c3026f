"""The simulated room: delay, gain and noise; and the real mic and speaker classes running through it."""

from __future__ import annotations

import asyncio

import numpy as np

from botson.config import EarsConfig
from botson.ears.bargein import BargeInDetector
from botson.ears.duplex_script import person_phrase, robot_reply
from botson.ears.echo import EchoCancelledSource, WebrtcEchoCanceller
from botson.ears.echo_reference import EchoReference
from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.ears.room import Room, RoomAcoustics
from botson.ears.sources import SoundDeviceMic
from botson.ears.vad import frame_level_db, make_vad
from botson.events import BargeIn
from botson.voice.speakers import SoundDeviceSpeaker


def test_an_impulse_comes_back_after_the_delay_at_the_gain() -> None:
    room = Room(RoomAcoustics(delay_ms=50, gain=0.5, noise_db=-120, seed=1))
    click = np.zeros(160, np.int16)
    click[0] = 20000
    room.play(click, at=1600)
    heard = room.hear(0, 8000).astype(np.float64)
    assert not np.abs(heard[: 1600 + 50 * 16 - 1]).max() > 1
    assert np.argmax(np.abs(heard)) == 1600 + 50 * 16
    energy_ratio = np.sum(heard**2) / 20000.0**2
    assert 0.2 < energy_ratio < 0.3  # gain 0.5 on a unit-energy response: a quarter of the energy


def test_the_person_and_the_noise_reach_the_mic() -> None:
    room = Room(RoomAcoustics(noise_db=-60, seed=2))
    phrase = person_phrase(0)
    assert room.say(phrase, at_ms=100.0) == 100.0
    heard = room.hear(0, 1600 + len(phrase.samples))
    assert -63 < frame_level_db(heard[:1600]) < -57
    assert np.corrcoef(heard[1600:].astype(float), phrase.samples.astype(float))[0, 1] > 0.99


async def _session(person_at_s: float | None, speaker_rate_hz: int = 16000) -> tuple[BargeIn | None, float, float]:
    """The real speaker plays a reply into a room; the real mic (48 kHz, resampled) hears it through the echo canceller.

    (A 22.05 kHz speaker self-interrupted here in about 1 run of 3 while the echo reference's resampler
    held blocks back: see echo_reference.RESAMPLE_QUALITY.)"""
    fake = FakeSoundDevice()
    fake.add_device("room mic", inputs=1, default_rate_hz=48000)
    fake.add_device("robot speaker", outputs=1, default_rate_hz=speaker_rate_hz, rates_hz=(speaker_rate_hz,))
    fake.place_in_room(Room(RoomAcoustics(delay_ms=30, gain=0.5, seed=5)))
    reference = EchoReference()
    speaker = SoundDeviceSpeaker("robot speaker", backend=fake, reference=reference)
    stage = EchoCancelledSource(SoundDeviceMic("room mic", backend=fake), WebrtcEchoCanceller(), reference)
    detector = BargeInDetector(make_vad(EarsConfig()), 250)
    loudest = {"db": -120.0}

    def note_level(_frame: np.ndarray) -> None:
        if stage.last_input is not None:
            loudest["db"] = max(loudest["db"], frame_level_db(stage.last_input))

    first, second = robot_reply(3, "espeak").resampled(speaker_rate_hz), robot_reply(0, "espeak").resampled(speaker_rate_hz)
    watch = asyncio.create_task(detector.watch(_Observed(stage, note_level)))
    await asyncio.sleep(0.3)
    for _ in range(3):  # the canceller learns the room (it is silenced until then)
        await speaker.play(first)
        await asyncio.sleep(0.3)  # the mic's last frames of it are still on their way
        if stage.converged:
            break
    assert stage.converged, stage.reference_heard_ms
    if person_at_s is not None:
        asyncio.get_running_loop().call_later(person_at_s, fake.speak_into, person_phrase(1))
    person_from_ms = stage.position_ms + 1000 * (person_at_s or 0.0)
    await speaker.play(second)
    await asyncio.sleep(0.5)
    detector.stop()
    event = await asyncio.wait_for(watch, timeout=10)
    stage.close()
    return event, loudest["db"], person_from_ms


ONSET_SLACK_MS = 300
"""How far before the scheduled start the detector's onset (its pre-roll) may fall (seen: 180 ms once)."""


class _Observed:
    """The stage, calling a function on each frame (to see how loud the raw mic was)."""

    def __init__(self, stage: EchoCancelledSource, seen: object) -> None:
        self.stage, self.seen, self.name = stage, seen, stage.name

    @property
    def position_ms(self) -> float:
        return self.stage.position_ms

    @property
    def last_input(self) -> np.ndarray | None:
        return self.stage.last_input

    async def frames(self):  # type: ignore[no-untyped-def]
        async for frame in self.stage.frames():
            self.seen(frame)  # type: ignore[operator]
            yield frame

    def mute(self, muted: bool) -> None:
        self.stage.mute(muted)

    def close(self) -> None:
        self.stage.close()


async def test_through_the_room_a_22khz_speakers_echo_reaches_the_mic_but_does_not_barge_in() -> None:
    event, loudest_db, _ = await _session(person_at_s=None, speaker_rate_hz=22050)
    assert loudest_db > -30  # the echo did reach the mic
    assert event is None


async def test_through_the_room_the_person_cutting_in_is_a_barge_in() -> None:
    event, _, person_from_ms = await _session(person_at_s=1.5)
    assert event is not None
    # person_from_ms is where the person was scheduled (call_later on the loop's clock) in the stage's
    # audio position, which lags real time by the mic's queued frames: an estimate good to ~0.3 s under load.
    assert event.audio_ms >= person_from_ms - ONSET_SLACK_MS
    assert event.detected_audio_ms >= person_from_ms
