"""When the person's last word ended (ears/last_word.py): in noise the VAD's last voiced frame comes late, the level
does not; clean, the VAD's end stands. The real endpointer and webrtc VAD on espeak-ng speech and seeded pink noise."""

from __future__ import annotations

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.base import Utterance
from botson.ears.endpoint import Endpointer, WebrtcVad
from botson.ears.last_word import last_loud_end_ms, last_word_at_ms, last_word_lag_ms
from botson.ears.sources import FakeMic
from botson.ears.testset import add_noise, trim_silence
from botson.voice.tts import EspeakTTS

LEAD_MS, TRAIL_MS = 300, 2000


async def _heard(snr_db: float | None, seed: int = 1) -> tuple[Utterance, float]:
    """The endpointer's utterance of a sentence said after LEAD_MS of room and followed by TRAIL_MS of it (pink
    noise at snr_db, or digital silence), and where the sentence really ended, ms of the mic's audio."""
    speech = trim_silence(EspeakTTS("en-us", 160, 50).synthesize("I like pizza very much.").resampled(SPEECH_RATE_HZ))
    samples = np.concatenate([np.zeros(LEAD_MS * 16, np.int16), speech.samples, np.zeros(TRAIL_MS * 16, np.int16)])
    audio, said_end_ms = Audio(samples, SPEECH_RATE_HZ), LEAD_MS + speech.duration_ms
    if snr_db is not None:
        audio = add_noise(audio, [(LEAD_MS, said_end_ms)], snr_db, seed)
    mic = FakeMic(realtime=False)
    mic.play(audio)
    utterance = await Endpointer(WebrtcVad(2), 800, 150, 15000, 8000, 300).listen(mic, lambda _event: None)
    assert utterance is not None
    return utterance, said_end_ms


async def test_in_noise_the_last_word_is_the_voice_not_the_vad() -> None:
    utterance, said_end_ms = await _heard(snr_db=10)
    assert utterance.end_audio_ms - said_end_ms > 1000, "webrtc calls the 10 dB noise after the voice speech"
    lag_ms = last_word_lag_ms(utterance)
    assert abs(utterance.end_audio_ms - lag_ms - said_end_ms) <= 300
    assert last_word_at_ms(utterance) == pytest.approx(utterance.speech_end_at_ms - lag_ms)


async def test_clean_the_vad_end_stands() -> None:
    utterance, said_end_ms = await _heard(snr_db=None)
    assert abs(utterance.end_audio_ms - said_end_ms) <= 100
    assert last_word_lag_ms(utterance) == 0.0
    assert last_word_at_ms(utterance) == utterance.speech_end_at_ms


def test_without_a_room_to_compare_with_there_is_no_loud_frame() -> None:
    # digital silence (a simulated mic's zeros) is no noise floor: a steady voice in it has nothing to stand above,
    # and the VAD's end stands (last_word_lag_ms 0)
    assert last_loud_end_ms(np.zeros(16000, np.int16)) is None
    assert last_loud_end_ms(np.zeros(100, np.int16)) is None
    tone = (8000 * np.sin(np.arange(8000) * 2 * np.pi * 200 / SPEECH_RATE_HZ)).astype(np.int16)
    assert last_loud_end_ms(np.concatenate([np.zeros(4800, np.int16), tone, np.zeros(3200, np.int16)])) is None
    hum = add_noise(Audio(np.concatenate([np.zeros(4800, np.int16), tone, np.zeros(9600, np.int16)]), SPEECH_RATE_HZ),
                    [(300, 800)], 20, seed=3)
    assert last_loud_end_ms(hum.samples) == pytest.approx(800, abs=20)  # in a room, the tone's end
