"""The benchmark's recorded person: eight different questions, synthesised once with piper and cached.

Each one hits a different row of the reference model's reply table, so every
sentiment (and gesture) is exercised.
"""

from __future__ import annotations

from pathlib import Path

from botson.audio import Audio, read_wav, write_wav
from botson.config import VoiceConfig, data_dir

BENCH_UTTERANCES = (
    "Hello Botson! My name is Sam.",
    "I am stuck on my crossword. What is a five letter word for happy?",
    "Thank you, that was really helpful.",
    "My cat was sick this week and I feel sad.",
    "Can you do a little dance for me?",
    "Why is the sky blue?",
    "I went to the market this morning and bought apples.",
    "Goodbye Botson, see you tomorrow.",
)
"""What the person says, one utterance a turn, in this order (repeated for more turns)."""

LEAD_SILENCE_MS = 400
"""Quiet before each utterance, as when someone pauses after pressing the button."""


def bench_utterance_dir() -> Path:
    """Where the recordings are cached (DATA_DIR/bench/utterances)."""
    return data_dir() / "bench" / "utterances"


def ensure_bench_utterances(folder: Path | None = None) -> list[tuple[str, Path]]:
    """(text, WAV path) for every utterance, synthesising the missing ones with piper."""
    folder = folder or bench_utterance_dir()
    pairs = [(text, folder / f"utterance-{i + 1:02d}.wav") for i, text in enumerate(BENCH_UTTERANCES)]
    missing = [(text, path) for text, path in pairs if not path.is_file()]
    if missing:
        from botson.profile import load_profile
        from botson.voice.tts import make_tts

        tts = make_tts(VoiceConfig(tts="piper"), load_profile("botson"))
        for text, path in missing:
            speech = tts.synthesize(text).resampled(16000)
            write_wav(path, Audio.concat([Audio.silence(LEAD_SILENCE_MS), speech]))
    return pairs


def load_utterance(path: Path) -> Audio:
    """One recording at the ears' rate."""
    return read_wav(path)
