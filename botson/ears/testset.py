"""The hearing test set: synthetic utterances with known speech boundaries, clean and in noise.

`python -m botson.ears.testset [OUT_DIR]` writes WAVs and manifest.json (default
OUT_DIR: $BOTSON_HOME/testsets/ears-v2). Each utterance is one to three phrases
spoken by piper or espeak-ng (several rates and pitches), joined by internal
pauses of 300-700 ms, with leading and trailing silence. Every utterance exists
in three conditions: clean, pink noise at 20 dB SNR and at 10 dB SNR. The
manifest records where each phrase starts and ends, in ms from the file start.
Generation is seeded, so every machine builds the same set.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, float_to_int16, write_wav
from botson.config import data_dir

VERSION = "ears-v2"
CONDITIONS = {"clean": None, "snr20": 20.0, "snr10": 10.0}
"""Condition name → signal-to-noise ratio in dB (None: no noise)."""
TRAILING_SILENCE_MS = 2500
"""Enough silence after the speech for the longest end silence measured."""

PHRASES: tuple[tuple[str, ...], ...] = (
    ("Hello Botson", "how are you today"),
    ("Can you tell me", "what the weather is like"),
    ("I would like to hear a joke", "about robots"),
    ("What time is it", "in Tokyo right now"),
    ("My name is Sarah", "and I am a teacher"),
    ("Please dance for me",),
    ("I had a really bad day at work",),
    ("Do you like music", "or do you prefer silence"),
    ("Tell me something interesting", "about the ocean"),
    ("Thank you very much", "that was helpful"),
    ("How many legs", "does a spider have"),
    ("Where is the nearest library",),
    ("I think", "I need a cup of coffee"),
    ("Goodbye Botson", "see you tomorrow"),
    ("What is your favorite color",),
    ("Could you please", "help me with my homework"),
    ("The cat is sleeping", "on the sofa", "next to the window"),
    ("Why is the sky blue",),
)
"""Each utterance's phrases; an internal pause goes between consecutive phrases."""

PIPER_VOICES = (("piper-slow", 1.2), ("piper", 1.0), ("piper-fast", 0.88))
"""Name and length scale of each piper variant."""
ESPEAK_VOICES = (("espeak-low", "en-us", 140, 30), ("espeak", "en-us", 175, 50),
                 ("espeak-high", "en-us", 205, 70), ("espeak-gb", "en-gb", 160, 45))
"""Name, voice, rate (wpm) and pitch of each espeak-ng variant."""


@dataclass
class Item:
    """One utterance of the set, as the manifest records it."""

    id: str
    voice: str
    text: str
    phrases_ms: list[tuple[float, float]]
    """Start and end of each phrase, ms from the start of the file."""
    duration_ms: float
    files: dict[str, str]
    """Condition → WAV file name."""

    @property
    def speech_start_ms(self) -> float:
        """Where the first phrase starts."""
        return self.phrases_ms[0][0]

    @property
    def speech_end_ms(self) -> float:
        """Where the last phrase ends."""
        return self.phrases_ms[-1][1]


def trim_silence(audio: Audio, threshold_db: float = -45.0) -> Audio:
    """The audio from its first to its last 10 ms window above the threshold (relative to full scale)."""
    window = SPEECH_RATE_HZ // 100
    samples = audio.samples.astype(np.float64)
    count = len(samples) // window
    rms = np.sqrt(np.mean(samples[: count * window].reshape(count, window) ** 2, axis=1))
    loud = np.flatnonzero(20 * np.log10(np.maximum(rms, 1e-6) / 32768) > threshold_db)
    if not len(loud):
        return Audio(audio.samples[:0], audio.sample_rate_hz)
    return Audio(audio.samples[loud[0] * window : (loud[-1] + 1) * window], audio.sample_rate_hz)


def pink_noise(count: int, rng: np.random.Generator) -> np.ndarray:
    """Unit-power 1/f noise (closer to room noise than white)."""
    spectrum = np.fft.rfft(rng.normal(size=count))
    freqs = np.fft.rfftfreq(count, 1 / SPEECH_RATE_HZ)
    spectrum /= np.sqrt(np.maximum(freqs, 20.0))
    noise = np.fft.irfft(spectrum, count)
    return noise / np.sqrt(np.mean(noise**2))


def add_noise(audio: Audio, phrases_ms: list[tuple[float, float]], snr_db: float, seed: int) -> Audio:
    """The audio with pink noise at snr_db relative to the speech's power (measured over the phrases)."""
    samples = audio.samples.astype(np.float64)
    speech = np.concatenate([samples[int(a * 16) : int(b * 16)] for a, b in phrases_ms])
    speech_power = float(np.mean(speech**2))
    noise = pink_noise(len(samples), np.random.default_rng(seed)) * np.sqrt(speech_power / 10 ** (snr_db / 10))
    return Audio(float_to_int16((samples + noise) / 32768.0), SPEECH_RATE_HZ)


class _Voices:
    """The synthesizers, each loaded the first time it is picked."""

    def __init__(self) -> None:
        self.names = [name for name, _ in PIPER_VOICES] + [name for name, *_ in ESPEAK_VOICES]
        self._loaded: dict[str, object] = {}

    def _load(self, name: str) -> object:
        """Build one named voice."""
        from botson.voice.tts import EspeakTTS, person_piper

        for piper_name, scale in PIPER_VOICES:
            if piper_name == name:
                return person_piper(length_scale=scale)
        _, voice, rate, pitch = next(v for v in ESPEAK_VOICES if v[0] == name)
        return EspeakTTS(voice, rate, pitch)

    def pick(self, index: int, family: str) -> tuple[str, object]:
        """The index-th voice of a family ('piper' or 'espeak'), cycling."""
        family_names = [n for n in self.names if n.startswith(family)]
        name = family_names[index % len(family_names)]
        if name not in self._loaded:
            self._loaded[name] = self._load(name)
        return name, self._loaded[name]


def _phrase_audio(tts: object, text: str) -> Audio:
    """One phrase, synthesized at 16 kHz and trimmed to its speech."""
    audio = tts.synthesize(text).resampled(SPEECH_RATE_HZ)  # type: ignore[attr-defined]
    return trim_silence(audio)


def build_utterance(tts: object, phrases: tuple[str, ...], rng: np.random.Generator) -> tuple[Audio, list[tuple[float, float]]]:
    """Leading silence, phrases with 300-700 ms pauses, trailing silence; and the phrase boundaries."""
    parts = [Audio.silence(float(rng.uniform(400, 1500)))]
    bounds: list[tuple[float, float]] = []
    at_ms = parts[0].duration_ms
    for i, phrase in enumerate(phrases):
        if i:
            pause = Audio.silence(float(rng.uniform(300, 700)))
            parts.append(pause)
            at_ms += pause.duration_ms
        spoken = _phrase_audio(tts, phrase)
        parts.append(spoken)
        bounds.append((round(at_ms, 1), round(at_ms + spoken.duration_ms, 1)))
        at_ms += spoken.duration_ms
    parts.append(Audio.silence(TRAILING_SILENCE_MS))
    return Audio.concat(parts), bounds


def default_dir() -> Path:
    """Where the set is cached: $BOTSON_HOME/testsets/ears-v2."""
    return data_dir() / "testsets" / VERSION


def load_manifest(folder: Path, version: str = VERSION) -> list[Item]:
    """The items of a built set of this version (empty if there is none)."""
    path = folder / "manifest.json"
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    if data.get("version") != version:
        return []
    return [Item(**{**row, "phrases_ms": [tuple(p) for p in row["phrases_ms"]]}) for row in data["items"]]


def build(folder: Path | None = None, force: bool = False, limit: int = 0) -> tuple[Path, list[Item]]:
    """Generate the set into folder (cached: an existing complete set is reused); limit: first N texts only."""
    folder = Path(folder) if folder else default_dir()
    items = [] if force else load_manifest(folder)
    if items and all((folder / f).is_file() for item in items for f in item.files.values()):
        return folder, items
    voices, rng, items = _Voices(), np.random.default_rng(20240601), []
    for index, phrases in enumerate(PHRASES[:limit] if limit else PHRASES):
        for family in ("piper", "espeak"):
            items.append(_make_item(folder, voices, index, phrases, family, rng))
    manifest = {"version": VERSION, "conditions": list(CONDITIONS), "items": [asdict(i) for i in items]}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return folder, items


def _make_item(folder: Path, voices: _Voices, index: int, phrases: tuple[str, ...], family: str,
               rng: np.random.Generator) -> Item:
    """Synthesize one utterance and write it in every condition."""
    name, tts = voices.pick(index, family)
    audio, bounds = build_utterance(tts, phrases, rng)
    item_id = f"{index:02d}-{family}"
    files: dict[str, str] = {}
    for condition, snr_db in CONDITIONS.items():
        noisy = audio if snr_db is None else add_noise(audio, bounds, snr_db, seed=index * 10 + int(snr_db))
        files[condition] = f"{condition}/{item_id}.wav"
        write_wav(folder / files[condition], noisy)
    return Item(item_id, name, " ".join(phrases), bounds, round(audio.duration_ms, 1), files)


def main(argv: list[str] | None = None) -> int:
    """Command line: build the set into the given folder or the default one."""
    args = sys.argv[1:] if argv is None else argv
    folder, items = build(Path(args[0]) if args else None, force="--force" in args)
    voices = sorted({i.voice for i in items})
    print(f"{len(items)} utterances x {len(CONDITIONS)} conditions in {folder} (voices: {', '.join(voices)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
