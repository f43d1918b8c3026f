"""Real microphone and speaker through PortAudio: run on a robot, skipped where there are none."""

from __future__ import annotations

import asyncio

import numpy as np
import pytest

from botson.audio import Audio
from botson.devices import list_input_devices
from botson.ears.sources import FRAME_SAMPLES, SoundDeviceMic

pytestmark = pytest.mark.hardware


def _has_output() -> bool:
    """True if PortAudio sees any output device."""
    import sounddevice as sd

    return any(d["max_output_channels"] > 0 for d in sd.query_devices())


@pytest.mark.skipif(not list_input_devices(), reason="no microphone on this machine")
async def test_real_mic_delivers_16k_frames() -> None:
    mic = SoundDeviceMic("default")
    frames = []
    async for frame in mic.frames():
        frames.append(frame)
        if len(frames) == 25:
            break
    mic.close()
    assert all(len(f) == FRAME_SAMPLES and f.dtype == np.int16 for f in frames)


@pytest.mark.skipif(not _has_output(), reason="no speaker on this machine")
async def test_real_speaker_plays_a_short_tone() -> None:
    from botson.voice.speakers import SoundDeviceSpeaker

    t = np.arange(4410) / 22050
    tone = Audio((3000 * np.sin(2 * np.pi * 440 * t)).astype(np.int16), 22050)
    assert await asyncio.wait_for(SoundDeviceSpeaker("default").play(tone), timeout=5)
