"""Barge-in at the ears level: the person cutting in is reported; coughs, doors, short noises and the echo are not."""

from __future__ import annotations

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.config import EarsConfig
from botson.ears.bargein import BARGE_IN, PAUSE, RESUME, BargeInDetector, pitch_strength
from botson.ears.duplex_script import cough, door, person_phrase, robot_reply, short_word
from botson.ears.echo import EchoCancelledSource, WebrtcEchoCanceller
from botson.ears.echo_reference import EchoReference
from botson.ears.endpoint import Endpointer
from botson.ears.room import Room, RoomAcoustics
from botson.ears.sources import FakeMic
from botson.ears.vad import make_vad
from botson.events import BargeIn


def _detector() -> BargeInDetector:
    return BargeInDetector(make_vad(EarsConfig()), min_speech_ms=250)


def _push_all(detector: BargeInDetector, audio: Audio) -> BargeIn | None:
    """Feed whole frames; the first BargeIn."""
    found = None
    samples = audio.samples
    for at in range(0, len(samples) - 319, 320):
        detector.push(samples[at : at + 320])
        found = found or detector.detected
    return found


def _pad(audio: Audio) -> Audio:
    return Audio.concat([Audio.silence(400), audio, Audio.silence(1000)])  # longer than a gap and a rejoin


def test_speech_is_pitched_and_noise_is_not() -> None:
    speech = person_phrase(0).samples
    voiced = [pitch_strength(speech[i : i + 640]) for i in range(0, len(speech) - 640, 320)]
    assert np.mean(np.array(voiced) > 0.45) > 0.4
    assert pitch_strength(cough().samples[:640]) < 0.45


def test_a_person_talking_is_a_barge_in_with_onset_and_detection_times() -> None:
    event = _push_all(_detector(), _pad(person_phrase(1)))
    assert event is not None
    assert 300 <= event.audio_ms <= 700
    assert event.detected_audio_ms - event.audio_ms >= 250
    assert event.speech_ms >= 250


@pytest.mark.parametrize("noise", ["cough", "door", "short"])
def test_a_cough_a_door_or_a_short_noise_is_not(noise: str) -> None:
    sound = {"cough": cough, "door": door, "short": short_word}[noise]()
    assert _push_all(_detector(), _pad(sound)) is None


def _verdicts(detector: BargeInDetector, audio: Audio) -> list[str]:
    """Every verdict push() gave over the audio, in order."""
    samples = audio.samples
    verdicts = [detector.push(samples[at : at + 320]) for at in range(0, len(samples) - 319, 320)]
    return [v for v in verdicts if v is not None]


def test_speech_pauses_the_voice_then_confirms_and_a_short_word_pauses_then_resumes() -> None:
    assert _verdicts(_detector(), _pad(person_phrase(4))) == [PAUSE, BARGE_IN]
    short = short_word()
    detector = _detector()
    assert _verdicts(detector, _pad(short)) == [PAUSE, RESUME]
    assert detector.noises == 1 and detector.detected is None
    assert len(detector.heard_frames()) >= detector.pre_roll_frames  # the next listen would still get it


def test_a_first_word_and_a_comma_are_one_barge_in_from_the_first_word() -> None:
    """"Wait, stop for a second": "Wait" alone is too short, but the words after the comma carry on from it."""
    detector = _detector()
    verdicts = _verdicts(detector, _pad(person_phrase(0)))
    assert verdicts == [PAUSE, BARGE_IN]  # the voice stays paused between "Wait," and "stop"
    assert detector.detected is not None and 380 <= detector.detected.audio_ms <= 480  # "Wait" starts at 400 ms


def test_reset_starts_over_for_the_next_reply() -> None:
    detector = _detector()
    assert _push_all(detector, _pad(person_phrase(3))) is not None
    detector.reset()
    assert detector.detected is None
    assert _push_all(detector, _pad(cough())) is None


async def _watch_room(gain: float, with_person: bool) -> tuple[BargeIn | None, BargeInDetector, EchoCancelledSource]:
    """A first reply teaches the canceller the room; over the second the person maybe cuts in at 1.5 s;
    watch() on the echo-cancelled mic during the second."""
    warm, reply = robot_reply(3, "espeak"), robot_reply(2, "espeak")  # piper's draws depend on earlier tests
    reply_at_ms = warm.duration_ms + 500
    room = Room(RoomAcoustics(delay_ms=30, gain=gain, seed=2))
    room.play(warm.samples, at=0)
    room.play(reply.samples, at=int(reply_at_ms * 16))
    if with_person:
        room.say(person_phrase(4), at_ms=reply_at_ms + 1500.0)
    mic = FakeMic()
    mic.play(Audio(room.hear(0, int((reply_at_ms + reply.duration_ms + 1000) * 16)), SPEECH_RATE_HZ))
    mic.silence(100)
    reference = EchoReference()
    reference.write_audio(warm, at_ms=0.0)
    stage = EchoCancelledSource(mic, WebrtcEchoCanceller(), reference)
    frames = stage.frames()
    while stage.position_ms < reply_at_ms:
        await frames.__anext__()
    await frames.aclose()
    assert stage.converged
    reference.write_audio(reply, at_ms=reply_at_ms)  # (the reference keeps only the last few seconds)
    detector = _detector()
    event = await detector.watch(_Until(stage, reply_at_ms + reply.duration_ms + 1000))
    return event, detector, stage


class _Until:
    """A source that ends after some audio (the reply is over)."""

    def __init__(self, inner: EchoCancelledSource, end_ms: float) -> None:
        self.inner, self.end_ms, self.name = inner, end_ms, inner.name
        self.last_input: np.ndarray | None = None

    @property
    def position_ms(self) -> float:
        return self.inner.position_ms

    async def frames(self):  # type: ignore[no-untyped-def]
        async for frame in self.inner.frames():
            self.last_input = self.inner.last_input
            yield frame
            if self.inner.position_ms >= self.end_ms:
                return

    def mute(self, muted: bool) -> None:
        self.inner.mute(muted)

    def close(self) -> None:
        self.inner.close()


@pytest.mark.parametrize("gain", [0.25, 1.0])
async def test_the_robots_own_echo_never_barges_in(gain: float) -> None:
    event, detector, _ = await _watch_room(gain, with_person=False)
    assert event is None and detector.detected is None


async def test_the_person_over_the_robot_barges_in_and_is_heard_from_the_first_syllable() -> None:
    event, detector, stage = await _watch_room(0.25, with_person=True)
    assert event is not None and event is detector.detected
    reply_at_ms = robot_reply(3, "espeak").duration_ms + 500
    assert reply_at_ms + 1400 <= event.audio_ms <= reply_at_ms + 2200
    endpointer = Endpointer(make_vad(EarsConfig()), end_silence_ms=500)
    utterance = await endpointer.listen(detector.replay(stage), lambda _e: None)
    assert utterance is not None
    assert utterance.start_audio_ms <= event.audio_ms
    assert utterance.audio.duration_ms >= person_phrase(4).duration_ms * 0.8


class _GatedStage:
    """A stage whose residue gate zeroed the first 100 ms of the person's words; last_words has them (ducked)."""

    name = "gated"

    def __init__(self, audio: Audio) -> None:
        self.audio, self.position_ms = audio, 0.0
        self.last_words: np.ndarray | None = None

    async def frames(self):  # type: ignore[no-untyped-def]
        samples = self.audio.samples
        for at in range(0, len(samples) - 319, 320):
            frame = samples[at : at + 320]
            self.last_words, self.position_ms = frame // 8, self.position_ms + 20  # ducked 18 dB
            yield np.zeros_like(frame) if 400 <= self.position_ms - 20 < 500 else frame

    def mute(self, muted: bool) -> None:
        """Nothing to mute."""

    def close(self) -> None:
        """Nothing to close."""


async def test_replay_gives_the_cancellers_output_before_its_gate_so_the_first_syllable_is_heard() -> None:
    audio = _pad(person_phrase(1))
    detector = _detector()
    event = await detector.watch(_GatedStage(audio))  # type: ignore[arg-type]
    assert event is not None
    replayed = np.concatenate(detector.heard_frames())
    onset = 400 * 16  # the phrase starts at 400 ms: its first 100 ms are zeros after the gate, ducked before it
    first = np.flatnonzero(audio.samples[onset:])[0] + onset
    kept_from = int(event.detected_audio_ms * 16) - len(replayed)  # the replay ends at the detection
    assert 0 <= kept_from <= first
    assert replayed[first - kept_from] == audio.samples[first] // 8  # the gated frame, ungated: not silence
    detector.replay_ungated = False
    assert await detector.watch(_GatedStage(audio)) is not None  # type: ignore[arg-type]
    assert not np.concatenate(detector.heard_frames())[first - kept_from :][:320].any()


def _ducked_verdicts(detector: BargeInDetector, person: Audio, with_linear: bool, ducked_ms: int = 400) -> list[str]:
    """The robot's echo (as loud as the person) with the person 400 ms in: WebRTC's frames hold nothing for
    ducked_ms of the person, then the person; the linear canceller's keep the person and 30 dB of echo residue."""
    echo = robot_reply(0, "espeak").samples.astype(np.int32)
    near = _pad(person).samples.astype(np.int32) if len(person.samples) else np.zeros(len(echo), np.int32)
    count = min(len(echo), len(near)) // 320 * 320
    raw, linear = echo[:count] + near[:count], echo[:count] // 32 + near[:count]
    verdicts = []
    for at in range(0, count, 320):
        ducked = at < (400 + ducked_ms) * 16
        frame = np.zeros(320, np.int16) if ducked else near[at : at + 320].astype(np.int16)
        verdicts.append(detector.push(frame, raw=raw[at : at + 320].astype(np.int16),
                                      linear=linear[at : at + 320].astype(np.int16) if with_linear else None))
    return [v for v in verdicts if v is not None]


def test_a_person_webrtc_ducked_is_heard_at_once_through_the_linear_cancellers_frame() -> None:
    with_linear, without = _detector(), _detector()
    assert _ducked_verdicts(with_linear, person_phrase(1), True) == [PAUSE, BARGE_IN]
    assert _ducked_verdicts(without, person_phrase(1), False) == [PAUSE, BARGE_IN]
    assert with_linear.detected is not None and without.detected is not None
    # the phrase starts at 400 ms, its first vowel about 100 ms later; WebRTC's frames are empty until 800 ms
    assert with_linear.detected.audio_ms < 650 and without.detected.audio_ms >= 800


@pytest.mark.parametrize("sound", ["echo alone", "door"])
def test_the_linear_cancellers_echo_residue_or_a_door_over_the_echo_is_not_the_person(sound: str) -> None:
    near = door() if sound == "door" else Audio(np.zeros(0, np.int16), SPEECH_RATE_HZ)
    assert _ducked_verdicts(_detector(), near, True) == []
