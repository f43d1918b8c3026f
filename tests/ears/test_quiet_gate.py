"""In a long pause after speech the noise gate stands higher (NoiseGatedVad.is_speech_after_quiet, the endpointer's
QUIET_GATE_AFTER_MS): one noise frame that webrtc calls speech no longer starts a long wait's silence again, and a
voice that goes on still does. The real endpointer and webrtc VAD, espeak-ng speech in seeded pink noise."""

from __future__ import annotations

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio
from botson.ears.endpoint import Endpointer
from botson.ears.sources import FakeMic
from botson.ears.testset import pink_noise, trim_silence
from botson.ears.vad import NoiseGatedVad, WebrtcVad, frame_level_db
from botson.voice.tts import EspeakTTS

FRAME = SPEECH_RATE_HZ // 50
END_SILENCE_MS = 1500
"""A long wait, as the unsure end's 1.2 s or the hold's 2 s."""
NOISE_DB = -50.0


def _speech(text: str) -> np.ndarray:
    return trim_silence(EspeakTTS("en-us", 160, 50).synthesize(text).resampled(SPEECH_RATE_HZ)).samples


def _room(ms: float, seed: int) -> np.ndarray:
    """Pink noise at NOISE_DB dBFS."""
    count = int(ms * SPEECH_RATE_HZ / 1000)
    return pink_noise(count, np.random.default_rng(seed)) * 32768 * 10 ** (NOISE_DB / 20)


def _floor_db() -> float:
    """The room's noise floor as the gate tracks it: the 10th percentile of its 20 ms frame levels."""
    room = _room(3000, seed=4)
    return float(np.percentile([frame_level_db(f) for f in room[: len(room) // FRAME * FRAME].reshape(-1, FRAME)], 10))


def _loudest_frame_at(samples: np.ndarray, over_floor_db: float) -> np.ndarray:
    """The speech's loudest 20 ms frame, scaled to over_floor_db above the room's floor."""
    frames = samples[: len(samples) // FRAME * FRAME].reshape(-1, FRAME).astype(np.float64)
    loudest = frames[int(np.argmax([frame_level_db(f) for f in frames]))]
    return loudest * 10 ** ((_floor_db() + over_floor_db - frame_level_db(loudest)) / 20)


async def _end_ms(parts: list[np.ndarray], room: bool = True) -> float:
    """Where the endpointer put the last voiced frame, ms of the mic's audio (in the room's noise, or in digital
    silence: a simulated mic)."""
    mixed = np.concatenate(parts)
    mixed = mixed + _room(len(mixed) * 1000 / SPEECH_RATE_HZ, seed=4) if room else mixed
    mic = FakeMic(realtime=False)
    mic.play(Audio(np.clip(mixed, -32768, 32767).astype(np.int16), SPEECH_RATE_HZ))
    mic.silence(4000)
    utterance = await Endpointer(NoiseGatedVad(WebrtcVad(2)), END_SILENCE_MS).listen(mic, lambda _event: None)
    assert utterance is not None
    return utterance.end_audio_ms


async def test_a_noise_frame_in_a_long_pause_does_not_start_its_silence_again() -> None:
    speech = _speech("That was really funny.")
    said_end_ms = (8000 + len(speech)) / 16
    # 8 dB over this estimate is some 7 over the floor the gate tracks (over speech too): it passes the 6 dB gate
    # (the silence started again there, 800 ms later) and not the quiet 8 dB one
    blip = _loudest_frame_at(speech, over_floor_db=8.0)
    blip_at = np.zeros(int(0.8 * SPEECH_RATE_HZ))
    blip_at[-FRAME:] = blip
    quiet = await _end_ms([np.zeros(8000), speech.astype(np.float64), np.zeros(int(3 * SPEECH_RATE_HZ))])
    blipped = await _end_ms([np.zeros(8000), speech.astype(np.float64), blip_at, np.zeros(int(3 * SPEECH_RATE_HZ))])
    assert abs(quiet - said_end_ms) <= 100
    assert blipped == quiet, "the frame 800 ms into the pause did not count as the voice"


async def test_a_voice_going_on_after_a_long_pause_is_still_heard() -> None:
    first, rest = _speech("That was really funny."), _speech("And a bit sad.")
    pause = np.zeros(int(0.9 * SPEECH_RATE_HZ))
    parts = [np.zeros(8000), first.astype(np.float64), pause, rest.astype(np.float64), np.zeros(3 * SPEECH_RATE_HZ)]
    for room in (True, False):
        end = await _end_ms(parts, room)
        assert abs(end - (8000 + len(first) + len(pause) + len(rest)) / 16) <= 100, room
