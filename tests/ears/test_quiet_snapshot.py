"""The quiet cue (ears.pause_quiet_db): the speculative pause snapshot starts when the voice goes quiet,
not after the VAD's hangover, and the end of the turn does not move."""

from __future__ import annotations

from collections.abc import AsyncIterator

import numpy as np
import pytest

from botson.audio import SPEECH_RATE_HZ
from botson.ears.base import FRAME_MS
from botson.ears.endpoint import HANGOVER_MAX_MS, TAIL_MS, Endpointer
from botson.ears.quiet import MIN_LEVEL_FRAMES, QuietCue
from botson.events import Event, SpeechEnded

FRAME_SAMPLES = SPEECH_RATE_HZ * FRAME_MS // 1000
LOUD, FADED, SILENT = "loud", "faded", "silent"
"""A loud voiced frame (-20 dBFS), a faded one the VAD still calls voiced (-70 dBFS: its hangover), silence."""


def _frame(kind: str) -> np.ndarray:
    """One 20 ms frame: a 220 Hz tone at -20 or -70 dBFS, or digital silence."""
    if kind == SILENT:
        return np.zeros(FRAME_SAMPLES, np.int16)
    amplitude = 32768 * 10 ** ((-20 if kind == LOUD else -70) / 20) * np.sqrt(2)
    t = np.arange(FRAME_SAMPLES) / SPEECH_RATE_HZ
    return (amplitude * np.sin(2 * np.pi * 220 * t)).astype(np.int16)


class ScriptedFrames:
    """An audio source and its VAD at once: plays the frames of a script, and calls loud and faded ones voiced."""

    name = "scripted"

    def __init__(self, script: list[tuple[str, int]]) -> None:
        self.kinds = [kind for kind, frames in script for _ in range(frames)]
        self.position_ms = 0.0
        self._verdicts: list[bool] = []

    async def frames(self) -> AsyncIterator[np.ndarray]:
        """The script's frames, then silence until the endpointer stops listening."""
        for kind in [*self.kinds, *[SILENT] * 200]:
            self._verdicts.append(kind != SILENT)
            yield _frame(kind)

    def is_speech(self, _frame: np.ndarray) -> bool:
        """The verdict for the frame just played."""
        return self._verdicts[-1]


async def _listen(script: list[tuple[str, int]], quiet_db: float) -> tuple[list[int], int, SpeechEnded]:
    """One utterance with the early hook at 100 ms; (frames in each pause snapshot, resumptions, SpeechEnded)."""
    source = ScriptedFrames(script)
    endpointer = Endpointer(source, end_silence_ms=1000, min_speech_ms=100, pre_roll_ms=0)
    endpointer.hook_pauses_early(100, quiet_db)
    snapshots: list[int] = []
    resumed: list[int] = []
    endpointer.on_pause = lambda audio: snapshots.append(len(audio.samples) // FRAME_SAMPLES)
    endpointer.on_resume = lambda: resumed.append(len(snapshots))
    events: list[Event] = []
    assert await endpointer.listen(source, events.append) is not None
    return snapshots, len(resumed), next(e for e in events if isinstance(e, SpeechEnded))


def test_a_frame_far_below_the_utterance_is_quiet() -> None:
    cue = QuietCue(35.0)
    loud, faded = _frame(LOUD), _frame(FADED)
    assert not cue.is_quiet(faded, voiced=True), "no level yet: a voiced frame is speech"
    for _ in range(MIN_LEVEL_FRAMES):
        assert not cue.is_quiet(loud, voiced=True)
    assert cue.level_db == pytest.approx(-20.0, abs=0.5)
    assert cue.is_quiet(faded, voiced=True) and cue.is_quiet(loud, voiced=False)
    assert not QuietCue(60.0).is_quiet(faded, voiced=True)
    cue.reset()
    assert cue.level_db is None


async def test_the_snapshot_starts_when_the_voice_fades_and_the_end_stays_the_vads() -> None:
    script = [(LOUD, 30), (FADED, 7)]  # 140 ms of hangover after the voice fades
    with_cue, resumed, ended = await _listen(script, 35.0)
    without, _, ended_without = await _listen(script, 0.0)
    assert without == [30 + 7 + 5, 30 + 7 + 10], "the VAD's snapshots: 100 ms and TAIL_MS into its silence"
    assert with_cue == [30 + 5, without[-1]], "100 ms into the faded frames (for the VAD's early one), then the tail's"
    assert resumed == 0, "the hangover after the quiet snapshot is not the person speaking again"
    assert ended.audio_ms == ended_without.audio_ms == 37 * FRAME_MS, "the end of speech is the VAD's"


async def test_the_voice_coming_back_makes_the_quiet_snapshot_stale() -> None:
    snapshots, resumed, _ = await _listen([(LOUD, 30), (FADED, 6), (LOUD, 10), (FADED, 2)], 35.0)
    assert snapshots[0] == 35 and resumed == 1


async def test_a_soft_voice_going_on_is_speech_after_the_hangover() -> None:
    soft_frames = (HANGOVER_MAX_MS + TAIL_MS) // FRAME_MS  # past the longest hangover
    snapshots, resumed, ended = await _listen([(LOUD, 30), (FADED, soft_frames)], 35.0)
    assert snapshots[0] == 35 and resumed == 1, "the quiet snapshot is stale once the soft voice outlasts a hangover"
    assert snapshots[1:] == [30 + soft_frames + 5, 30 + soft_frames + 10], "the VAD's two, as without the cue"
    assert ended.audio_ms == (30 + soft_frames) * FRAME_MS
