"""The benchmark's recorded person: eight different questions, synthesised once with seeded piper and cached.

Each one hits a different row of the reference model's reply table, so every
sentiment (and gesture) is exercised.
"""

from __future__ import annotations

from pathlib import Path

from botson.audio import Audio, read_wav
from botson.config import data_dir
from botson.demo import synthesize_person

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

def bench_utterance_dir() -> Path:
    """Where the recordings are cached (DATA_DIR/bench/utterances-v2; v2: by the seeded voice, the same on every
    machine, tts.PERSON_VOICE_SEED)."""
    return data_dir() / "bench" / "utterances-v2"


def ensure_bench_utterances(folder: Path | None = None) -> list[tuple[str, Path]]:
    """(text, WAV path) for every utterance, synthesising the missing ones with piper."""
    paths = synthesize_person(BENCH_UTTERANCES, folder or bench_utterance_dir(), "utterance")
    return list(zip(BENCH_UTTERANCES, paths, strict=True))


def load_utterance(path: Path) -> Audio:
    """One recording at the ears' rate."""
    return read_wav(path)
