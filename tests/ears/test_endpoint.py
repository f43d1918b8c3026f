"""The endpointer on synthetic audio: pre-roll, pauses, clicks, steady noise, silence."""

from __future__ import annotations

import numpy as np

from botson.audio import Audio
from botson.ears.base import Utterance
from botson.ears.endpoint import Endpointer, EnergyVad, WebrtcVad, make_vad
from botson.ears.sources import FakeMic
from botson.events import Event, NoSpeech, SpeechEnded, SpeechStarted

from .sounds import click, noise


def _endpointer(**overrides: int) -> Endpointer:
    """A webrtc endpointer with short test-friendly limits."""
    settings = {"end_silence_ms": 500, "min_speech_ms": 150, "max_utterance_ms": 8000,
                "no_speech_timeout_ms": 3000, "pre_roll_ms": 300} | overrides
    return Endpointer(WebrtcVad(2), **settings)


async def _listen(mic: FakeMic, endpointer: Endpointer) -> tuple[Utterance | None, list[Event]]:
    """One listen on the mic, with the events it emitted."""
    events: list[Event] = []
    utterance = await endpointer.listen(mic, events.append, turn=1)
    return utterance, events


def _first_voiced_ms(audio: Audio) -> float:
    """Where the audio first gets loud, milliseconds."""
    loud = np.flatnonzero(np.abs(audio.samples.astype(np.int32)) > 500)
    return 1000.0 * loud[0] / audio.sample_rate_hz


async def test_pre_roll_keeps_the_first_syllable(speech: Audio) -> None:
    mic = FakeMic()
    mic.silence(1000)
    mic.play(speech)
    utterance, events = await _listen(mic, _endpointer())
    assert utterance is not None
    onset_ms = 1000 + _first_voiced_ms(speech)
    assert utterance.start_audio_ms - 300 <= onset_ms
    # The utterance holds the very first loud samples of the speech, with silence before them.
    assert _first_voiced_ms(utterance.audio) >= 100
    assert [type(e) for e in events] == [SpeechStarted, SpeechEnded]


async def test_end_is_reported_where_speech_stops(speech: Audio) -> None:
    mic = FakeMic()
    mic.silence(500)
    mic.play(speech)
    mic.silence(2000)
    utterance, events = await _listen(mic, _endpointer())
    assert utterance is not None
    true_end_ms = 500 + speech.duration_ms
    assert abs(utterance.end_audio_ms - true_end_ms) < 300
    ended = events[-1]
    assert isinstance(ended, SpeechEnded) and ended.audio_ms == utterance.end_audio_ms
    assert ended.speech_end_at_ms == utterance.speech_end_at_ms <= utterance.detected_at_ms


async def test_pause_inside_speech_is_not_a_turn_end(speech: Audio, speech_second: Audio) -> None:
    mic = FakeMic()
    mic.silence(300)
    mic.play(speech)
    mic.silence(600)
    mic.play(speech_second)
    mic.silence(2000)
    utterance, _ = await _listen(mic, _endpointer(end_silence_ms=1000))
    assert utterance is not None
    whole_ms = speech.duration_ms + 600 + speech_second.duration_ms
    assert utterance.end_audio_ms - utterance.start_audio_ms > whole_ms - 400


async def test_short_pause_ends_turn_when_end_silence_is_shorter(speech: Audio, speech_second: Audio) -> None:
    mic = FakeMic()
    mic.play(speech)
    mic.silence(900)
    mic.play(speech_second)
    utterance, _ = await _listen(mic, _endpointer(end_silence_ms=500))
    assert utterance is not None
    assert utterance.end_audio_ms < speech.duration_ms + 300


async def test_click_does_not_start_a_turn(speech: Audio) -> None:
    mic = FakeMic()
    mic.silence(500)
    mic.play(click(40))
    mic.silence(1500)
    mic.play(speech)
    utterance, events = await _listen(mic, _endpointer(min_speech_ms=200))
    assert utterance is not None
    assert utterance.start_audio_ms > 1900, "the click at 500 ms must not start the turn"
    assert sum(isinstance(e, SpeechStarted) for e in events) == 1


async def test_click_alone_times_out_as_no_speech() -> None:
    mic = FakeMic()
    mic.play(click(60))
    utterance, events = await _listen(mic, _endpointer(min_speech_ms=200, no_speech_timeout_ms=2000))
    assert utterance is None
    assert isinstance(events[-1], NoSpeech)


async def test_steady_noise_ends_at_max_length() -> None:
    mic = FakeMic()
    mic.play(noise(20000, -20))
    utterance, events = await _listen(mic, _endpointer(max_utterance_ms=3000))
    assert utterance is not None
    assert 2500 <= utterance.audio.duration_ms <= 3800
    assert isinstance(events[-1], SpeechEnded)


async def test_steady_noise_ends_at_max_length_with_energy_vad() -> None:
    mic = FakeMic()
    mic.play(noise(20000, -20))
    endpointer = Endpointer(EnergyVad(), 500, 150, 3000, 3000, 300)
    utterance, _ = await _listen(mic, endpointer)
    assert utterance is not None and utterance.audio.duration_ms <= 3800


async def test_silence_is_no_speech() -> None:
    mic = FakeMic()
    utterance, events = await _listen(mic, _endpointer(no_speech_timeout_ms=1500))
    assert utterance is None
    assert len(events) == 1 and isinstance(events[0], NoSpeech)
    assert "1500" in events[0].reason
    assert 1400 <= mic.position_ms <= 1600


async def test_energy_vad_finds_speech(speech: Audio) -> None:
    mic = FakeMic()
    mic.silence(500)
    mic.play(speech)
    endpointer = Endpointer(EnergyVad(), 500, 150, 8000, 3000, 300)
    utterance, _ = await _listen(mic, endpointer)
    assert utterance is not None
    assert abs(utterance.end_audio_ms - (500 + speech.duration_ms)) < 400


async def test_successive_turns_on_one_mic(speech: Audio, speech_second: Audio) -> None:
    mic = FakeMic()
    mic.play(speech)
    mic.silence(1000)
    mic.play(speech_second)
    endpointer = _endpointer()
    first, _ = await _listen(mic, endpointer)
    second, _ = await _listen(mic, endpointer)
    assert first is not None and second is not None
    assert second.start_audio_ms > first.end_audio_ms + 500


async def test_muted_mic_hears_nothing(speech: Audio) -> None:
    mic = FakeMic()
    mic.play(speech)
    mic.mute(True)
    utterance, _ = await _listen(mic, _endpointer(no_speech_timeout_ms=3000))
    assert utterance is None
    assert mic.heard_while_muted_ms > 1000


async def test_noise_gate_ends_the_turn_in_steady_room_noise(speech: Audio) -> None:
    from botson.config import EarsConfig
    from botson.ears.testset import add_noise

    clean = Audio.concat([Audio.silence(1500), speech, Audio.silence(3000)])
    true_end_ms = 1500 + speech.duration_ms
    noisy = add_noise(clean, [(1500, true_end_ms)], snr_db=10, seed=3)
    mic = FakeMic()
    mic.play(noisy)
    endpointer = Endpointer(make_vad(EarsConfig()), 700, 150, 15000, 3000, 300)
    utterance, _ = await _listen(mic, endpointer)
    assert utterance is not None
    assert abs(utterance.end_audio_ms - true_end_ms) < 500
    assert mic.position_ms < true_end_ms + 1500, "the turn ended soon after the speech, not at the end of the noise"
