"""Speex's linear echo canceller (libspeexdsp through ctypes) and its use for the words over the robot."""

from __future__ import annotations

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.bargein import ReplayedSource
from botson.ears.double_talk import double_talk, level_db
from botson.ears.duplex_script import person_phrase, robot_reply
from botson.ears.echo import EchoCancelledSource, WebrtcEchoCanceller
from botson.ears.echo_reference import EchoReference
from botson.ears.room import Room, RoomAcoustics
from botson.ears.sources import FakeMic
from botson.ears.speex import SpeexEchoCanceller


def test_speex_removes_the_echo_and_keeps_the_person_whole_while_the_robot_talks() -> None:
    row = double_talk("speex", gain=1.0, delay_ms=20, turns=2, seed=1)
    assert row["echo_removed_db"] > 12.0
    for window in ("0_100", "100_300", "300_end"):
        assert row[f"person_kept_{window}_ms_worst_db"] > -1.0, window


def test_speex_frames_of_any_length_come_back_the_same_length() -> None:
    canceller = SpeexEchoCanceller()
    mic = (1000 * np.sin(np.arange(500) / 5)).astype(np.int16)
    assert len(canceller.process(mic, np.zeros(500, np.int16))) == 500


async def _stage_over_a_reply() -> tuple[EchoCancelledSource, float, float]:
    """A webrtc stage with speex for the words: three replies teach both the room (speex needs 8-10 s of the robot
    to cut its echo by 20 dB), then the person cuts into the next reply 1.5 s in. Returns the stage, the person's
    onset and the reply's end (stage milliseconds)."""
    warm, reply = Audio.concat([robot_reply(3), robot_reply(4), robot_reply(5)]), robot_reply(1)
    reply_at_ms = warm.duration_ms + 500
    room = Room(RoomAcoustics(delay_ms=20, gain=1.0, seed=4))
    room.play(warm.samples, at=0)
    room.play(reply.samples, at=int(reply_at_ms * 16))
    person_at_ms = reply_at_ms + 1500.0
    room.say(person_phrase(1), at_ms=person_at_ms)
    mic = FakeMic()
    mic.play(Audio(room.hear(0, int((reply_at_ms + reply.duration_ms + 1000) * 16)), SPEECH_RATE_HZ))
    reference = EchoReference()
    reference.write_audio(warm, at_ms=0.0)
    stage = EchoCancelledSource(mic, WebrtcEchoCanceller(), reference, words=SpeexEchoCanceller())
    frames = stage.frames()
    while stage.position_ms < reply_at_ms:
        await frames.__anext__()
    await frames.aclose()
    reference.write_audio(reply, at_ms=reply_at_ms)  # (the reference keeps only the last few seconds)
    return stage, person_at_ms, reply_at_ms + reply.duration_ms


async def test_the_words_frame_is_speexs_while_the_robot_plays_and_webrtcs_after() -> None:
    stage, person_at_ms, reply_ms = await _stage_over_a_reply()
    assert stage.name.endswith("aec:webrtc+speex")
    words_level, after, trusted = [], [], []
    async for frame in stage.frames():
        assert stage.last_words is not None and stage.last_cancelled is not None
        at_ms = stage.position_ms - 20
        if person_at_ms <= at_ms < person_at_ms + 300:
            trusted.append(stage.linear_trusted)
            words_level.append(level_db(stage.last_words) - level_db(stage.last_input))  # type: ignore[arg-type]
        if at_ms >= reply_ms + 500:  # the echo has died away: the words are WebRTC's frame
            after.append(np.array_equal(stage.last_words, frame) and np.array_equal(frame, stage.last_cancelled))
        if at_ms >= reply_ms + 800:
            break
    assert all(trusted)  # the first reply taught speex the room: it cuts the echo by over 20 dB
    assert np.median(words_level) > -3.0  # the person's first 300 ms: speex keeps them (mic: person + echo)
    assert after and all(after)


async def test_a_replayed_source_goes_on_with_the_stages_frames_for_the_words() -> None:
    stage, _, _ = await _stage_over_a_reply()
    replayed = ReplayedSource(stage, [np.ones(320, np.int16)])
    seen = []
    async for frame in replayed.frames():
        seen.append(frame is stage.last_words or np.array_equal(frame, stage.last_words))  # type: ignore[arg-type]
        if len(seen) == 40:
            break
    assert not seen[0] and all(seen[1:])
