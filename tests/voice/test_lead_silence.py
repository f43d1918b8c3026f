"""A reply's first sentence starts at its first sound: piper's 30 to 60 ms of lead silence is cut there only."""

from __future__ import annotations

import asyncio

import numpy as np

from botson.audio import Audio
from botson.conversation.voice_out import VoicePipeline
from botson.voice.loudness import LEAD_KEEP_MS, without_lead_silence
from botson.voice.speakers import RecordingSpeaker
from botson.voice.tts import PiperTTS

RATE_HZ = 16000


def _silence_then_tone(silence_ms: int, tone_ms: int = 300) -> Audio:
    """silence_ms of digital silence, then a -20 dBFS tone."""
    tone = (3277 * np.sin(2 * np.pi * 220 * np.arange(RATE_HZ * tone_ms // 1000) / RATE_HZ)).astype(np.int16)
    return Audio(np.concatenate([np.zeros(RATE_HZ * silence_ms // 1000, np.int16), tone]), RATE_HZ)


class LeadSilenceTTS:
    """Every sentence: 60 ms of silence, then 300 ms of tone (piper's shape, without piper)."""

    name = "lead-silence"

    def synthesize(self, text: str) -> Audio:
        return _silence_then_tone(60)


def test_the_lead_silence_is_cut_to_the_kept_margin() -> None:
    cut = without_lead_silence(_silence_then_tone(60))
    assert cut.duration_ms == 300 + LEAD_KEEP_MS
    unchanged = _silence_then_tone(5)
    assert without_lead_silence(unchanged) is unchanged, "less lead than the margin: nothing to cut"
    silent = Audio.silence(200)
    assert without_lead_silence(silent) is silent, "no sound at all: left whole"


async def test_only_the_replys_first_sentence_is_cut() -> None:
    speaker = RecordingSpeaker(realtime=False)
    voice = VoicePipeline(LeadSilenceTTS(), speaker, lambda _e: None, turn=1, mic=None)
    voice.start()
    voice.say("One.")
    voice.say("Two.")
    await asyncio.wait_for(voice.finish(), 10)
    assert [a.duration_ms for a in speaker.played()] == [300 + LEAD_KEEP_MS, 360], \
        "the second sentence's lead silence is part of the pause between sentences"


def test_piper_starts_its_sentences_with_silence_worth_cutting() -> None:
    audio = PiperTTS().synthesize("Hello there!")
    assert without_lead_silence(audio).duration_ms < audio.duration_ms
