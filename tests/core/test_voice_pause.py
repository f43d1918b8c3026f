"""The reply's voice while someone may be talking over it: a resume and a new pause in one go leave it paused."""

from __future__ import annotations

import asyncio

from botson.audio import Audio
from botson.conversation.voice_out import VoicePipeline
from botson.voice.speakers import RecordingSpeaker


class ToneTTS:
    """'Synthesises' 500 ms of a constant tone per sentence (the test is about playback, not the voice)."""

    name = "tone"

    def synthesize(self, text: str) -> Audio:
        return Audio(Audio.silence(500).samples + 1000, 16000)


async def test_a_resume_then_a_pause_before_playback_ran_keeps_the_voice_paused() -> None:
    """The detector can say RESUME and PAUSE within one burst of backlogged mic frames (a loaded machine):
    the playback task, woken by the resume, must see the new pause and not play on (nor miss the fade)."""
    speaker = RecordingSpeaker(realtime=True)
    voice = VoicePipeline(ToneTTS(), speaker, lambda _e: None, turn=1, mic=None)
    voice.start()
    voice.pause()  # paused before anything plays
    voice.say("One.")
    await asyncio.sleep(0.2)  # synthesised, waiting for the go
    voice.resume()
    voice.pause()  # in the same breath: the playback task has not run yet
    await asyncio.sleep(0.3)
    assert not speaker.starts_ms  # nothing started playing while paused
    voice.resume()
    await asyncio.wait_for(voice.finish(), 10)
    assert sum(a.duration_ms for a in speaker.played()) == 500.0
