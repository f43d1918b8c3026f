"""A synthesised person (the bench's, the demo's, the test sets') is the same recording in every process.

piper samples durations and voice from onnxruntime's random generator; unseeded, each process drew differently,
so each machine benchmarked and evaluated different audio. tts.person_piper seeds it (PERSON_VOICE_SEED).
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

from botson.audio import read_wav
from botson.demo import synthesize_person
from botson.voice.tts import PiperTTS, person_piper

TEXTS = ("My cat was sick this week and I feel sad.", "Hello there!")
DIGEST_SCRIPT = (
    "import hashlib\n"
    "from botson.voice.tts import person_piper\n"
    "tts = person_piper()\n"
    f"print(' '.join(hashlib.sha1(tts.synthesize(t).samples.tobytes()).hexdigest() for t in {TEXTS!r}))\n"
)


def _digests(tts: PiperTTS) -> str:
    """One hash per text, synthesised in order by this voice."""
    return " ".join(hashlib.sha1(tts.synthesize(text).samples.tobytes()).hexdigest() for text in TEXTS)


def test_a_seeded_person_says_the_same_in_every_process_whatever_was_said_before() -> None:
    here = _digests(person_piper())
    PiperTTS().synthesize("Something else, unseeded, first.")
    again = _digests(person_piper())
    other = subprocess.run([sys.executable, "-c", DIGEST_SCRIPT], capture_output=True, text=True, timeout=120,
                           check=True).stdout.strip()
    assert here == again == other


def test_a_missing_recording_is_made_again_with_the_others_so_each_is_the_seeded_one(tmp_path: Path) -> None:
    first = synthesize_person(TEXTS, tmp_path, "person")
    kept = [read_wav(path).samples.tobytes() for path in first]
    first[1].unlink()
    again = synthesize_person(TEXTS, tmp_path, "person")
    assert [read_wav(path).samples.tobytes() for path in again] == kept
