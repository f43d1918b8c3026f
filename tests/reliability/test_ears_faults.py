"""Ears faults, end to end: spoken turns through the fake mic, the VAD and whisper."""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np

from botson.audio import Audio
from botson.bench.utterances import BENCH_UTTERANCES, bench_utterance_dir, load_utterance
from botson.conversation.robot import MIC_LOST_TEXT
from botson.conversation.turns.half_duplex import NOT_UNDERSTOOD_TEXT, NOTHING_HEARD_TEXT
from botson.demo import synthesize_person
from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.ears.sources import SoundDeviceMic
from botson.events import Event
from botson.reliability.faults import FlakyRecogniser
from botson.reliability.rig import Rig, start_rig

QUICK_EARS = {"ears.no_speech_timeout_ms": 1500, "ears.speculative_reply": False}


def hello() -> Audio:
    """The person saying 'Hello Botson! My name is Sam.' (piper, synthesised once)."""
    return load_utterance(synthesize_person(BENCH_UTTERANCES[:1], bench_utterance_dir(), "utterance")[0])


async def spoken_rig(tmp_path: Path) -> Rig:
    return await start_rig(tmp_path, audio=True, overrides=QUICK_EARS)


async def test_a_recogniser_that_raises_gets_a_say_it_again(tmp_path: Path) -> None:
    rig = await spoken_rig(tmp_path)
    try:
        eager = rig.robot.ears.stt  # type: ignore[union-attr]
        flaky = FlakyRecogniser(eager.stt)
        eager.stt = flaky
        flaky.fail_next(10)
        await rig.speak(hello())
        assert rig.heard(1) == [NOT_UNDERSTOOD_TEXT]
        assert any(message.startswith("ears:") for message in rig.errors(1))
        flaky.fail_next(0)
        rig.robot.ears.stt.stt = flaky.stt  # type: ignore[union-attr]  # the recogniser recovers
        result = await rig.speak(hello())
        assert result is not None and "sam" in result.transcript.lower() and rig.heard(2)
        assert len(rig.recorder.turns()) == 2
    finally:
        await rig.close()


async def test_a_mic_that_gives_only_silence_says_nothing_was_heard(tmp_path: Path) -> None:
    rig = await spoken_rig(tmp_path)
    try:
        assert await rig.robot.hear_and_reply() is None
        assert rig.heard(1) == [NOTHING_HEARD_TEXT]
    finally:
        await rig.close()


async def test_a_mic_that_gives_only_clipping_never_breaks_the_turn(tmp_path: Path) -> None:
    rig = await spoken_rig(tmp_path)
    try:
        square = np.where(np.arange(16000 * 2) // 20 % 2 == 0, 32767, -32768).astype(np.int16)
        await rig.speak(Audio(square, 16000))
        assert rig.heard(1)  # a reply, or a line asking to say it again: never silence
        result = await rig.speak(hello())
        assert result is not None and rig.heard(result.turn)
    finally:
        await rig.close()


async def _until(rig: Rig, kind: str, text: str = "", timeout_s: float = 30.0) -> None:
    """Wait (generously) for an event of a kind, with text in it when given."""
    seen = asyncio.Event()

    def look(event: Event) -> None:
        if event.kind == kind and text in getattr(event, "text", ""):
            seen.set()

    for event in rig.events:
        look(event)
    rig.robot.bus.listen(look)
    await asyncio.wait_for(seen.wait(), timeout=timeout_s)


async def test_the_mic_vanishing_mid_turn_ends_the_turn_and_the_conversation_goes_on_when_back(
        tmp_path: Path) -> None:
    sound = FakeSoundDevice()
    sound.add_device("usb mic", inputs=1)
    rig = await start_rig(tmp_path, audio=True, overrides=QUICK_EARS,
                          source=SoundDeviceMic("usb mic", backend=sound))
    try:
        person = hello()
        sound.speak_into(Audio.concat([Audio.silence(300), person, Audio.silence(1500)]))
        turn = asyncio.create_task(rig.robot.hear_and_reply())
        await _until(rig, "speech_started")
        sound.unplug("usb mic")  # mid-sentence: the rest of it never arrives
        await _until(rig, "audio_started", text="microphone")
        assert rig.heard(1) == [MIC_LOST_TEXT]
        assert any(m.startswith("ears:") and "stopped delivering" in m for m in rig.errors(1))
        assert not turn.done()  # it waits for the mic
        sound.replug("usb mic")
        lost = await asyncio.wait_for(turn, timeout=10)
        assert lost is not None and lost.reply == MIC_LOST_TEXT
        sound.speak_into(Audio.concat([Audio.silence(300), person, Audio.silence(1500)]))
        result = await asyncio.wait_for(rig.robot.hear_and_reply(), timeout=60)
        assert result is not None and "sam" in result.transcript.lower() and rig.heard(2)
        rows = rig.recorder.turns()
        assert [r["turn"] for r in rows] == [1, 2] and rows[0]["reply"] == MIC_LOST_TEXT
    finally:
        await rig.close()
