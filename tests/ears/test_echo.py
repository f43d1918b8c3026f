"""The echo stage: the reference timeline, the webrtc canceller on a simulated room, engines and fallbacks."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.config import EarsConfig
from botson.ears import make_hearing
from botson.ears.duplex_script import robot_reply
from botson.ears.echo import (
    EchoCancelledSource,
    WebrtcEchoCanceller,
    echo_canceller,
    words_canceller,
)
from botson.ears.echo_reference import EchoReference
from botson.ears.room import Room, RoomAcoustics
from botson.ears.sources import FakeMic
from botson.ears.speex import SpeexEchoCanceller
from botson.errors import ConfigError


def test_reference_reads_what_played_over_the_same_time_and_silence_elsewhere() -> None:
    reference = EchoReference()
    block = np.arange(1, 321, dtype=np.int16)
    reference.write(block, SPEECH_RATE_HZ, at_ms=1000.0)
    reference.write(block, SPEECH_RATE_HZ, at_ms=1021.0)  # 1 ms of jitter: placed right after the first
    window = reference.read(990.0, 800)
    assert not window[:160].any()
    assert np.array_equal(window[160:480], block)
    assert np.array_equal(window[480:800], block)
    assert not reference.read(2000.0, 320).any()


def test_reference_resamples_a_speaker_at_another_rate() -> None:
    reference = EchoReference()
    tone = (8000 * np.sin(2 * np.pi * 440 * np.arange(4410) / 44100)).astype(np.int16)
    reference.write_audio(Audio(tone, 44100), at_ms=0.0)
    assert abs(len(np.flatnonzero(reference.read(0.0, 3200))) - 1600) < 40  # 100 ms at 16 kHz


@pytest.mark.parametrize("rate_hz", [22050, 44100, 48000])
def test_a_speakers_blocks_at_another_rate_are_in_the_reference_as_soon_as_they_play(rate_hz: int) -> None:
    """Block by block as the output callback writes them (20 ms each): every block is readable at once and in
    its place. (soxr's HQ stream held 22.05 kHz blocks back 31-65 ms and let them out in bursts: the echo stage
    read silence where the robot had played, and runs were re-placed: a 22.05 kHz speaker interrupted itself.)"""
    reference = EchoReference()
    block_samples = rate_hz // 50
    t_s = np.arange(2 * rate_hz) / rate_hz  # 2 s of voice-like harmonics whose pitch glides (deterministic)
    pitch = 2 * np.pi * np.cumsum(120 + 60 * np.sin(2 * np.pi * 1.5 * t_s)) / rate_hz
    voice = sum(np.sin(k * pitch) / k for k in range(1, 12)) * (0.6 + 0.4 * np.sin(2 * np.pi * 3 * t_s))
    samples = (6000 * voice).astype(np.int16)
    speech = Audio(samples, rate_hz).resampled(SPEECH_RATE_HZ)
    for index in range(len(samples) // block_samples):
        at_ms = 1000.0 + 20.0 * index
        reference.write(samples[index * block_samples : (index + 1) * block_samples], rate_hz, at_ms)
        assert reference.late_by_ms(at_ms + 20.0) <= 1.0, index
    played = reference.read(1000.0, len(speech.samples) - 640).astype(np.float64)
    expected = speech.samples[: len(played)].astype(np.float64)
    lag = int(np.argmax(np.correlate(played[8000:16000], expected[8000 - 80 : 16000 + 80], "valid"))) - 80
    assert abs(lag) <= 2  # samples: in its place, not shifted against the echo
    assert np.corrcoef(played, expected)[0, 1] > 0.95


def test_reference_late_only_while_a_playback_runs() -> None:
    reference = EchoReference()
    reference.write(np.ones(320, np.int16), SPEECH_RATE_HZ, at_ms=0.0)
    assert reference.late_by_ms(100.0) == pytest.approx(80.0)
    reference.end_run()
    assert reference.late_by_ms(100.0) == 0.0


def test_engines_none_falls_back_with_a_reason_speex_is_real_and_unknown_is_refused() -> None:
    assert echo_canceller("none") == (None, "ears.echo_cancel = 'none'")
    assert isinstance(echo_canceller("speex")[0], SpeexEchoCanceller)
    assert isinstance(echo_canceller("webrtc")[0], WebrtcEchoCanceller)
    both, words = echo_canceller("webrtc+speex")[0], words_canceller("webrtc+speex")[0]
    assert isinstance(both, WebrtcEchoCanceller) and isinstance(words, SpeexEchoCanceller)
    assert words_canceller("webrtc") == (None, "")
    with pytest.raises(ConfigError, match="allowed values are webrtc\\+speex, webrtc, speex, none"):
        echo_canceller("krisp")


def _frames(audio: Audio) -> list[np.ndarray]:
    """Whole 20 ms frames."""
    count = len(audio.samples) // 320
    return [audio.samples[i * 320 : (i + 1) * 320] for i in range(count)]


def test_webrtc_removes_most_of_the_robots_echo_in_a_room() -> None:
    reply = robot_reply(0, "espeak")
    room = Room(RoomAcoustics(delay_ms=40, gain=1.0, seed=3))
    room.play(reply.samples, at=0)
    mic = Audio(room.hear(0, len(reply.samples)), SPEECH_RATE_HZ)
    reference = EchoReference()
    reference.write_audio(reply, at_ms=0.0)
    canceller = WebrtcEchoCanceller()
    cleaned = [canceller.process(f, reference.read(i * 20.0, 320)) for i, f in enumerate(_frames(mic))]
    half = len(cleaned) // 2  # after it has converged
    before = np.mean(np.concatenate(_frames(mic)[half:]).astype(float) ** 2)
    after = np.mean(np.concatenate(cleaned[half:]).astype(float) ** 2)
    assert 10 * np.log10(before / after) > 20.0


async def test_stage_on_a_fake_mic_hears_the_person_and_not_the_echo() -> None:
    reply = robot_reply(1, "espeak")
    room = Room(RoomAcoustics(delay_ms=20, gain=0.5, seed=4))
    room.play(reply.samples, at=0)
    mic = FakeMic()
    mic.play(Audio(room.hear(0, len(reply.samples)), SPEECH_RATE_HZ))
    reference = EchoReference()
    reference.write_audio(reply, at_ms=0.0)
    stage = EchoCancelledSource(mic, WebrtcEchoCanceller(), reference)
    loud = 0
    count = len(reply.samples) // 320
    async for frame in stage.frames():
        loud += int(np.sqrt(np.mean(frame.astype(float) ** 2)) > 100)  # above -50 dBFS
        count -= 1
        if not count:
            break
    assert stage.full_duplex
    # 56 of the 208 frames are loud at the mic once the stage has converged; the canceller and the residue gate
    # usually leave 0 of them (AEC3 left 9 in one run of ~25, under load): a quarter is the line for 'echo gone'.
    assert loud <= 14


def test_hearing_says_half_duplex_once_without_a_reference(capsys: pytest.CaptureFixture[str]) -> None:
    config = EarsConfig(eager_transcribe=False)
    hearing = make_hearing(config, 500, source=FakeMic(), stt=object(), duplex=True)  # type: ignore[arg-type]
    make_hearing(config, 500, source=FakeMic(), stt=object(), duplex=True)  # type: ignore[arg-type]
    assert not hearing.full_duplex
    assert capsys.readouterr().err.count("half-duplex") == 1


def test_hearing_with_a_reference_cancels_echo() -> None:
    config = EarsConfig(eager_transcribe=False)
    hearing = make_hearing(config, 500, source=FakeMic(), stt=object(), reference=EchoReference())  # type: ignore[arg-type]
    assert hearing.full_duplex and hearing.source.name.endswith("aec:webrtc+speex")


async def test_a_late_reference_turns_the_stage_half_duplex_once() -> None:
    reasons: list[str] = []
    reference = EchoReference()
    reference.write(np.ones(320, np.int16), SPEECH_RATE_HZ, at_ms=-1000.0)  # a playback that stopped writing
    mic = FakeMic()
    stage = EchoCancelledSource(mic, WebrtcEchoCanceller(), reference, on_fallback=reasons.append)
    frames = stage.frames()
    for _ in range(3):
        await frames.__anext__()
    await frames.aclose()
    assert not stage.full_duplex
    assert len(reasons) == 1 and "late" in reasons[0]


async def test_a_reference_a_little_behind_the_mic_is_waited_for_and_stays_full_duplex() -> None:
    """The speaker's callback thread can stall (the GIL, under load): a frame waits for its reference."""
    reasons: list[str] = []
    reference = EchoReference()
    tone = (3000 * np.sin(2 * np.pi * 300 * np.arange(320) / SPEECH_RATE_HZ)).astype(np.int16)
    mic = FakeMic()
    mic.play(Audio(np.tile(tone, 50), SPEECH_RATE_HZ))
    reference.write(tone, SPEECH_RATE_HZ, at_ms=0.0)  # a playback runs
    stage = EchoCancelledSource(mic, WebrtcEchoCanceller(), reference, on_fallback=reasons.append)

    async def speaker_behind_the_mic() -> None:
        for block in range(1, 50):
            await asyncio.sleep(0.01)
            reference.write(tone, SPEECH_RATE_HZ, at_ms=20.0 * block)

    writing = asyncio.create_task(speaker_behind_the_mic())
    frames = stage.frames()
    for _ in range(40):
        await frames.__anext__()
    await frames.aclose()
    writing.cancel()
    assert stage.full_duplex and reasons == []


def test_an_echo_cancelled_mic_gets_full_duplex_and_a_plain_or_paper_one_does_not() -> None:
    from botson.config import Config
    from botson.conversation.build import _echo_reference
    from botson.conversation.turns.choose import turn_taking_for
    from botson.conversation.turns.full_duplex import FullDuplex
    from botson.conversation.turns.half_duplex import HalfDuplex
    from botson.profile import load_profile

    config, botson, paper = Config(ears=EarsConfig(duplex="auto")), load_profile("botson"), load_profile("paper")
    assert _echo_reference(Config(), botson, None, None) is None, "half duplex (the default) needs no reference"
    reference = _echo_reference(config, botson, None, None)
    assert reference is not None
    assert _echo_reference(config, paper, None, None) is None
    assert _echo_reference(config, botson, FakeMic(), None) is None
    ears = EarsConfig(eager_transcribe=False)
    hearing = make_hearing(ears, 500, source=FakeMic(), stt=object(), reference=reference, duplex=True)  # type: ignore[arg-type]
    assert turn_taking_for(config, botson, hearing.source) is FullDuplex
    assert turn_taking_for(config, botson, FakeMic()) is HalfDuplex
