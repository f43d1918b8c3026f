"""Audio buffers and WAV files: 16-bit mono PCM, resampled to what a stage needs."""

from __future__ import annotations

import io
import wave
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from botson.errors import AudioFormatError, OutputPathError

SPEECH_RATE_HZ = 16000
"""Sample rate the ears work at."""


@dataclass(frozen=True)
class Audio:
    """Mono 16-bit PCM samples with their sample rate."""

    samples: np.ndarray
    """int16 samples, one channel."""
    sample_rate_hz: int

    @property
    def duration_ms(self) -> float:
        """Length in milliseconds."""
        return 1000.0 * len(self.samples) / self.sample_rate_hz

    def resampled(self, rate_hz: int) -> Audio:
        """This audio at another sample rate (soxr, high quality)."""
        if rate_hz == self.sample_rate_hz:
            return self
        import soxr

        floats = self.samples.astype(np.float32) / 32768.0
        out = soxr.resample(floats, self.sample_rate_hz, rate_hz)
        return Audio(float_to_int16(out), rate_hz)

    def as_float32(self) -> np.ndarray:
        """Samples scaled to [-1, 1) as float32 (what Whisper wants)."""
        return self.samples.astype(np.float32) / 32768.0

    @staticmethod
    def silence(duration_ms: float, rate_hz: int = SPEECH_RATE_HZ) -> Audio:
        """Digital silence of the given length."""
        return Audio(np.zeros(int(rate_hz * duration_ms / 1000), np.int16), rate_hz)

    @staticmethod
    def concat(parts: list[Audio]) -> Audio:
        """Join audio pieces that share a sample rate."""
        if not parts:
            return Audio.silence(0)
        rate = parts[0].sample_rate_hz
        pieces = [p.resampled(rate).samples for p in parts]
        return Audio(np.concatenate(pieces).astype(np.int16), rate)


def float_to_int16(samples: np.ndarray) -> np.ndarray:
    """Clip float samples in [-1, 1] to int16."""
    return np.clip(np.round(samples * 32767.0), -32768, 32767).astype(np.int16)


def _decode_frames(raw: bytes, width: int, channels: int) -> np.ndarray:
    """PCM bytes of any common width to mono int16."""
    if width == 1:
        data = (np.frombuffer(raw, np.uint8).astype(np.int16) - 128) << 8
    elif width == 2:
        data = np.frombuffer(raw, "<i2").astype(np.int16)
    elif width == 3:
        b = np.frombuffer(raw, np.uint8).reshape(-1, 3)
        data = ((b[:, 2].astype(np.int8).astype(np.int32) << 8) | b[:, 1]).astype(np.int16)
    elif width == 4:
        data = (np.frombuffer(raw, "<i4") >> 16).astype(np.int16)
    else:
        raise AudioFormatError(f"unsupported WAV sample width {width} bytes")
    if channels > 1:
        usable = len(data) - len(data) % channels
        data = data[:usable].reshape(-1, channels).mean(axis=1).astype(np.int16)
    return data


def read_wav(path: str | Path, rate_hz: int | None = SPEECH_RATE_HZ) -> Audio:
    """Read a PCM WAV (any width, channels, rate) as mono int16, resampled to rate_hz."""
    path = Path(path)
    if not path.is_file():
        raise AudioFormatError(f"{path}: no such WAV file")
    try:
        with wave.open(str(path), "rb") as wav:
            width, channels, rate = wav.getsampwidth(), wav.getnchannels(), wav.getframerate()
            raw = wav.readframes(wav.getnframes())
    except (wave.Error, EOFError, OSError) as exc:
        reason = f" ({exc})" if str(exc) else ""
        raise AudioFormatError(f"{path}: not a readable PCM WAV file{reason}; convert it with "
                               f"`sox '{path}' -b 16 -c 1 -r 16000 out.wav`") from None
    samples = _decode_frames(raw, width, channels)
    if len(samples) == 0:
        raise AudioFormatError(f"{path}: the WAV file holds no audio")
    audio = Audio(samples, rate)
    return audio.resampled(rate_hz) if rate_hz else audio


def wav_bytes(audio: Audio) -> bytes:
    """The audio as a mono 16-bit PCM WAV file, in memory (for files and for HTTP uploads)."""
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(audio.sample_rate_hz)
        wav.writeframes(audio.samples.astype("<i2").tobytes())
    return buffer.getvalue()


def write_wav(path: str | Path, audio: Audio) -> Path:
    """Write mono 16-bit PCM; creates the parent folder."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(wav_bytes(audio))
    except OSError as exc:
        raise OutputPathError(f"cannot write the WAV file {path} ({exc.strerror or exc}); "
                              "give a writable file path") from None
    return path
