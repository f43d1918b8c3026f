"""Sentence-by-sentence speech: events, time to first audio, mute, stop, long and empty text."""

from __future__ import annotations

import asyncio

import pytest

from botson.ears.sources import FakeMic
from botson.events import AudioEnded, AudioStarted, Event
from botson.voice.speakers import RecordingSpeaker
from botson.voice.speech import MutedWhilePlaying, SentenceVoice
from botson.voice.tts import EspeakTTS

THREE = "Hello there, I am Botson. I like to dance with my friends. What would you like to talk about?"


@pytest.fixture
def espeak() -> EspeakTTS:
    """The robotic voice (fast)."""
    return EspeakTTS("en-us", 220, 50)


async def test_sentences_play_in_order_with_events(espeak: EspeakTTS) -> None:
    events: list[Event] = []
    speaker = RecordingSpeaker(realtime=False)
    report = await SentenceVoice(espeak, speaker, events.append, turn=3).say(THREE)
    assert len(report.sentences) == 3
    started = [e for e in events if isinstance(e, AudioStarted)]
    assert [e.text for e in started] == report.sentences
    assert sum(isinstance(e, AudioEnded) and not e.stopped for e in events) == 3
    assert all(e.turn == 3 for e in events)
    assert report.first_audio_ms is not None and report.first_audio_ms >= 0
    assert len(speaker.played()) == 3 and not report.stopped


async def test_mic_is_muted_while_the_voice_plays(espeak: EspeakTTS) -> None:
    mic = FakeMic()
    muted_at_start: list[bool] = []

    def watch(event: Event) -> None:
        if isinstance(event, AudioStarted | AudioEnded):
            muted_at_start.append(mic.muted)

    await SentenceVoice(espeak, RecordingSpeaker(realtime=False), watch, mute=mic.mute).say(THREE)
    assert muted_at_start == [True] * 6
    assert not mic.muted


async def test_muted_while_playing_wrapper(espeak: EspeakTTS) -> None:
    mic = FakeMic()
    seen: list[bool] = []
    speaker = MutedWhilePlaying(RecordingSpeaker(realtime=False), mic.mute)
    await speaker.play(espeak.synthesize("Hello."), on_start=lambda: seen.append(mic.muted))
    assert seen == [True] and not mic.muted


async def test_stop_mid_sentence_drops_the_rest(espeak: EspeakTTS) -> None:
    events: list[Event] = []
    voice = SentenceVoice(espeak, RecordingSpeaker(realtime=True), events.append)
    task = asyncio.create_task(voice.say(THREE))
    await asyncio.sleep(0.5)
    voice.stop()
    report = await asyncio.wait_for(task, timeout=5)
    assert report.stopped
    assert sum(isinstance(e, AudioStarted) for e in events) == 1
    assert any(isinstance(e, AudioEnded) and e.stopped for e in events)


async def test_ten_thousand_characters_start_fast_and_stop_cleanly(espeak: EspeakTTS) -> None:
    text = ("The quick brown fox jumps over the lazy dog again and again. " * 200)[:10000]
    voice = SentenceVoice(espeak, RecordingSpeaker(realtime=True))
    task = asyncio.create_task(voice.say(text))
    await asyncio.sleep(1.0)
    voice.stop()
    report = await asyncio.wait_for(task, timeout=5)
    assert len(report.sentences) > 100
    assert len(report.synth_ms) <= 10, "synthesis stays a few sentences ahead of playback"
    assert report.first_audio_ms is not None, "speaking started within the second before stop()"


@pytest.mark.parametrize("text", ["", "   ", "😀😀", "<br/>", "日本語のテキスト"])
async def test_nothing_speakable_plays_nothing(espeak: EspeakTTS, text: str) -> None:
    events: list[Event] = []
    speaker = RecordingSpeaker(realtime=False)
    report = await SentenceVoice(espeak, speaker, events.append).say(text)
    assert report.sentences == [] and report.first_audio_ms is None
    assert events == [] and speaker.played() == []
