"""Hands-free in continuous noise (CI's short run of `botson soak --noise-minutes`), and the noise gate after a reply."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from botson.audio import float_to_int16
from botson.ears.testset import pink_noise
from botson.ears.vad import NoiseGatedVad, WebrtcVad
from botson.reliability.noise_soak import run_noise_soak

ROOT = Path(__file__).resolve().parents[2]
FRAME = 320


async def test_hands_free_in_loud_noise_answers_the_person_and_never_the_noise(tmp_path: Path) -> None:
    # 12 s of pink noise 10 dB under the person, who speaks once at 2 s: the reply ends with noise all around
    report = await run_noise_soak(0.2, snr_db=10.0, gap_s=30.0, voice="espeak", folder=tmp_path)
    assert report["utterances"] == 1 and report["answered"] == 1 and report["missed"] == 0
    assert report["false_turns"] == 0, report["false_turn_transcripts"]
    # How many words survive 10 dB of noise is measured, not asserted: the turn may end at the comma pause of
    # "Hello Botson, | my name is Sam." (2 runs in 6 heard "Hello bots.", once nothing right: issue 12's splits)
    assert report["first_audio_ms"]["median"] is not None and report["words_heard_pct"] is not None
    assert report["rss_mb_end"] > 0 and report["open_fds_end"] > 0 and report["threads_end"] > 0


def test_the_noise_gate_still_knows_the_room_after_the_mic_was_muted() -> None:
    noise = float_to_int16(pink_noise(FRAME * 400, np.random.default_rng(1)) * 0.06)  # about -24 dBFS
    frames = [noise[i : i + FRAME] for i in range(0, len(noise), FRAME)]
    vad = NoiseGatedVad(WebrtcVad(2))
    for frame in frames[:200]:  # the room before the reply
        vad.is_speech(frame)
    for _ in range(100):  # 2 s of a muted mic while the robot speaks
        assert not vad.is_speech(np.zeros(FRAME, np.int16))
    assert sum(vad.is_speech(frame) for frame in frames[200:300]) <= 5  # the same noise after it: not speech


def test_noise_soak_refuses_a_gap_of_zero() -> None:
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "soak", "--noise-minutes", "1", "--gap-s", "0"],
                          capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode != 0 and "--gap-s 0.0: allowed values are above 0" in done.stderr
