"""Sources: WAV files of every common shape, the fake mic's verbs, a missing device."""

from __future__ import annotations

import time
import wave
from pathlib import Path

import numpy as np
import pytest

from botson.audio import Audio, write_wav
from botson.config import EarsConfig
from botson.ears import make_source
from botson.ears.sources import FRAME_SAMPLES, FakeMic, SoundDeviceMic, WavSource
from botson.errors import AudioFormatError, DeviceError

from .sounds import noise


def _write_raw_wav(path: Path, samples: bytes, rate_hz: int, channels: int, width: int) -> Path:
    """A WAV with any header values, for odd formats."""
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(channels)
        wav.setsampwidth(width)
        wav.setframerate(rate_hz)
        wav.writeframes(samples)
    return path


async def _all_frames(source: WavSource) -> list[np.ndarray]:
    """Every frame of a WAV source."""
    return [frame async for frame in source.frames()]


async def test_wav_source_yields_20ms_frames_and_pads_the_last(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "a.wav", noise(1010, -20))
    frames = await _all_frames(WavSource(path, realtime=False))
    assert len(frames) == 51
    assert all(f.dtype == np.int16 and len(f) == FRAME_SAMPLES for f in frames)
    assert not frames[-1][160:].any()


async def test_wav_source_stereo_48k_is_16k_mono(tmp_path: Path) -> None:
    mono = noise(500, -20, seed=1).resampled(48000).samples
    stereo = np.repeat(mono, 2).astype("<i2").tobytes()
    path = _write_raw_wav(tmp_path / "s.wav", stereo, 48000, 2, 2)
    frames = await _all_frames(WavSource(path, realtime=False))
    assert len(frames) == 25


async def test_wav_source_8bit(tmp_path: Path) -> None:
    raw = (np.random.default_rng(0).integers(100, 156, 8000)).astype(np.uint8).tobytes()
    path = _write_raw_wav(tmp_path / "b.wav", raw, 8000, 1, 1)
    frames = await _all_frames(WavSource(path, realtime=False))
    assert len(frames) == 50
    assert max(int(np.abs(f).max()) for f in frames) > 1000


def test_truncated_wav_reads_what_is_there(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "t.wav", noise(1000, -20))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    source = WavSource(path, realtime=False)
    assert 400 <= source.audio.duration_ms <= 600


def test_not_a_wav_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "x.wav"
    path.write_text("this is not audio")
    with pytest.raises(AudioFormatError, match="not a readable PCM WAV"):
        WavSource(path)
    with pytest.raises(AudioFormatError, match="no such WAV"):
        WavSource(tmp_path / "missing.wav")


async def test_wav_source_paces_in_real_time(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "a.wav", noise(400, -20))
    start_s = time.monotonic()
    frames = await _all_frames(WavSource(path, realtime=True))
    assert len(frames) == 20
    assert time.monotonic() - start_s >= 0.35


async def test_fake_mic_plays_then_yields_silence_until_closed(tmp_path: Path) -> None:
    mic = FakeMic()
    mic.play_wav(write_wav(tmp_path / "a.wav", noise(100, -20)))
    mic.silence(40)
    frames = []
    async for frame in mic.frames():
        frames.append(frame)
        if len(frames) == 20:
            mic.close()
    assert len(frames) == 20
    assert all(f.any() for f in frames[:5])
    assert not any(f.any() for f in frames[5:])
    assert mic.queued_ms == 0


def test_make_source_picks_the_wav(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "a.wav", Audio.silence(100))
    assert isinstance(make_source(EarsConfig(), str(path)), WavSource)


def test_missing_mic_names_the_device() -> None:
    with pytest.raises(DeviceError, match="no-such-mic-here"):
        SoundDeviceMic("no-such-mic-here")


def _tone(rate_hz: int, duration_ms: float, freq_hz: float = 440.0) -> np.ndarray:
    """A sine tone as int16."""
    t = np.arange(int(rate_hz * duration_ms / 1000)) / rate_hz
    return (10000 * np.sin(2 * np.pi * freq_hz * t)).astype(np.int16)


@pytest.mark.parametrize("rate_hz", [16000, 44100, 48000])
def test_frame_assembler_resamples_device_blocks_to_16k(rate_hz: int) -> None:
    from botson.ears.sources import FrameAssembler

    assembler = FrameAssembler(rate_hz)
    tone = _tone(rate_hz, 1000)
    block = rate_hz * 20 // 1000
    frames = [f for i in range(0, len(tone), block) for f in assembler.push(tone[i : i + block])]
    assert 47 <= len(frames) <= 50
    assert all(len(f) == FRAME_SAMPLES for f in frames)
    joined = np.concatenate(frames[5:45]).astype(np.float64)
    peak_hz = np.argmax(np.abs(np.fft.rfft(joined))) * 16000 / len(joined)
    assert abs(peak_hz - 440) < 10


def test_list_input_devices_is_a_list() -> None:
    from botson.devices import list_input_devices

    devices = list_input_devices()
    assert isinstance(devices, list)
    if not devices:
        pytest.skip("no input audio device on this machine (a real mic is needed for the rest)")
    assert {"index", "name", "channels", "default_rate_hz"} <= set(devices[0])
