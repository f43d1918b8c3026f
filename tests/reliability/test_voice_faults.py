"""Voice faults, end to end: the voice engine failing on sentences, the speaker vanishing mid-reply."""

from __future__ import annotations

import asyncio
from pathlib import Path

from botson.ears.fake_sounddevice import FakeSoundDevice
from botson.reliability.faults import FlakyVoice
from botson.reliability.rig import start_rig
from botson.voice.speakers import SoundDeviceSpeaker


async def test_the_voice_failing_on_one_sentence_still_says_the_rest(tmp_path: Path) -> None:
    rig = await start_rig(tmp_path)
    try:
        flaky = FlakyVoice(rig.robot.tts)
        rig.robot.tts = flaky
        flaky.fail_next(3)  # the first sentence fails, and fails again on both retries
        result = await rig.say("Hello, how are you?")
        assert result.reply.startswith("Hello there! It is lovely")
        assert rig.heard(1)[0].startswith("It is lovely")  # "Hello there!" was skipped, the rest was said
        assert any("sentence skipped" in message for message in rig.errors(1))
        flaky.fail_next(2)  # passing failures: retried, nothing lost
        await rig.say("Hello again!")
        assert " ".join(rig.heard(2)) == rig.recorder.turns()[-1]["reply"]
    finally:
        await rig.close()


async def test_the_speaker_vanishing_mid_reply_ends_the_turn_and_plays_again_once_back(tmp_path: Path) -> None:
    rig = await start_rig(tmp_path)
    sound = FakeSoundDevice()
    sound.add_device("usb speaker", outputs=2)
    rig.robot.speaker = SoundDeviceSpeaker("usb speaker", backend=sound)
    try:
        turn = asyncio.create_task(rig.say("Hello, how are you?"))
        for _ in range(600):
            if rig.heard(1):
                break
            await asyncio.sleep(0.05)
        sound.unplug("usb speaker")
        await turn
        assert any(message.startswith("speaker:") for message in rig.errors(1))
        assert len(rig.recorder.turns()) == 1  # the turn is in the record all the same
        sound.replug("usb speaker")
        await rig.say("Are you back?")
        assert rig.heard(2) and not any(m.startswith("speaker:") for m in rig.errors(2))
        assert len(sound.played()) >= 2
    finally:
        await rig.close()
