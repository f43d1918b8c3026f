"""The offline demo: a person's recorded questions played through the whole loop.

The person's side is synthesised once with the project's own TTS (piper, a
little slower than the robot) and cached, so a fresh machine needs nothing
but the packages.
"""

from __future__ import annotations

from pathlib import Path

from botson.audio import Audio, read_wav, write_wav
from botson.config import data_dir

DEMO_UTTERANCES = (
    "Hello Botson! My name is Sam.",
    "I am stuck on my crossword. What is a five letter word for happy?",
    "Thank you! Can you do a little dance for me?",
    "Do you remember my name?",
)
"""One conversation: later turns lean on earlier ones, so the history matters."""

DEMO_INTERRUPTION = ("Please tell me a long story about a little robot who lives by the sea.",
                     "Wait, stop. Tell me a joke instead.")
"""A last exchange where the person cuts into the reply (full duplex: the profile allows it, the fake mic is
echo-free), and what they say over it."""
CUT_IN_AFTER_S = 0.3
"""The person starts talking this long after the reply's first audio, seconds (the demo's small model can
answer in one short sentence)."""

LEAD_SILENCE_MS = 400


def utterance_dir() -> Path:
    """Where the demo's recorded questions are cached (v2: by the seeded voice, the same on every machine)."""
    return data_dir() / "demo" / "utterances-v2"


def ensure_utterances(folder: Path | None = None) -> list[Path]:
    """The demo's WAV files, synthesised on first use."""
    return synthesize_person(DEMO_UTTERANCES, folder or utterance_dir(), "person")


def ensure_interruption(folder: Path | None = None) -> list[Path]:
    """The interruption exchange's WAV files (the request, the words said over the reply), made on first use."""
    return synthesize_person(DEMO_INTERRUPTION, folder or utterance_dir(), "interrupt")


def synthesize_person(texts: tuple[str, ...], folder: Path, stem: str) -> list[Path]:
    """WAVs of a person saying each text (piper, after a short pause), cached. When any is missing, all are made
    again, in order, by one seeded voice (tts.person_piper): piper's draws depend on what it said before, so only
    then is each recording the same on every machine."""
    paths = [folder / f"{stem}-{i + 1:02d}.wav" for i in range(len(texts))]
    if not all(path.is_file() for path in paths):
        from botson.voice.tts import person_piper

        tts = person_piper()
        for path, text in zip(paths, texts, strict=True):
            speech = tts.synthesize(text).resampled(16000)
            write_wav(path, Audio.concat([Audio.silence(LEAD_SILENCE_MS), speech]))
    return paths


def utterance_audio(path: Path) -> Audio:
    """One recorded question at the ears' rate."""
    return read_wav(path)
