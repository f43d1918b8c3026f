"""The end-of-turn test set: sentences with a pause inside them, beside finished questions and statements.

A mid-sentence pause is synthesised inside ONE utterance, so the words before
it keep the level tone of an unfinished phrase (a fragment synthesised alone
ends with a falling tone and is a different thing): espeak-ng reads SSML with
a `<break time="..."/>` after the unfinished phrase (`-m`); piper synthesises
the whole sentence and silence is inserted at the quietest point near where
the unfinished phrase ends (its share of the two phrases' lengths said alone).
Pauses last 650 to 1000 ms (seeded). Finished turns are whole sentences from
both engines: questions, statements and short answers ('Yes.', 'No thanks.').
A held-out part (ids 'held-...': other sentences, other espeak voices) is never
used to choose a threshold; `botson eval ears --turns` reports it apart. Every
item exists clean and with pink noise at 20 and at 10 dB SNR. `python -m
botson.ears.turnset [OUT_DIR]` builds it (default $BOTSON_HOME/testsets/turns-v4);
the manifest is the testset's format. The v1 and v2 items come first and are unchanged;
v3 adds finished questions of both kinds (yes/no, which a person ends rising;
wh-questions, falling or level) and pauses after a greeting, thanks or a name
and its comma ('Hi robot, | I have a question.'), where a person often goes on.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, write_wav
from botson.config import data_dir
from botson.ears.testset import Item, add_noise, load_manifest, trim_silence

VERSION = "turns-v4"
CONDITIONS = {"clean": None, "snr20": 20.0, "snr10": 10.0}
LEAD_MS, TRAIL_MS = 600, 2600
"""Silence before the speech, and after it (more than the longest end silence)."""
PAUSE_RANGE_MS = (650, 1000)
PAUSED: tuple[tuple[str, str], ...] = (
    ("I was thinking about", "going to the beach tomorrow."),
    ("Can you tell me", "what the weather is like?"),
    ("My favourite animal is the", "giraffe."),
    ("I want to", "learn how to dance."),
    ("Yesterday I went to the", "market with my sister."),
    ("Could you please", "remind me about the meeting?"),
    ("I think that", "robots are really cool."),
    ("What do you know about", "the planet Mars?"),
    ("I was tired because", "I stayed up late."),
    ("I would like", "a glass of water please."),
    ("The best thing about school is", "lunch time."),
    ("Do you want to", "play a game with me?"),
)
"""Unfinished phrase, then the rest of the one sentence after the pause."""
FINISHED: tuple[str, ...] = (
    "What is your name?", "Tell me a joke.", "I had a great day today.", "How old are you?",
    "Can you dance for me?", "The weather is lovely today.", "Where do you live?", "I like pizza.",
    "Good morning Botson.", "What time is it in Tokyo?", "My sister is a doctor.", "Thank you very much.",
)
SHORT_ANSWERS: tuple[str, ...] = ("No.", "Yes please.", "Sure.", "Thanks.")
"""Short finished turns (tuning part)."""
HELD_PAUSED: tuple[tuple[str, str], ...] = (
    ("Can you help me", "find my keys?"),
    ("I really like", "playing football with my friends."),
    ("Tomorrow I have to", "go to the dentist."),
    ("Do you know", "how tall a giraffe is?"),
    ("My brother said that", "you can sing."),
    ("Please tell me", "a story about dragons."),
    ("I am going to", "visit my grandmother."),
    ("Would you like", "to hear a song?"),
    ("The thing I want most is", "a new bicycle."),
    ("Why do you", "always blink like that?"),
    ("I saw a", "big dog in the park."),
    ("When I grow up", "I want to be a pilot."),
)
"""Held out: never used to choose a threshold."""
HELD_FINISHED: tuple[str, ...] = (
    "Yes.", "No thanks.", "Do you like music?", "I am hungry.", "Sing me a song.", "What is the capital of France?",
    "That was funny.", "Okay.", "Can we play a game?", "I live in London.", "Goodbye Botson.", "How are you today?",
)
QUESTIONS: tuple[str, ...] = (
    "Are you a robot?", "Is it going to rain today?", "Have you ever seen the sea?", "Can you see me?",
    "Why is grass green?", "Who is your best friend?", "What is the biggest animal in the world?",
    "I lost my pencil again. Where did I put it?",
)
"""Finished questions (v3, tuning part): yes/no first, then wh-questions (one after a statement)."""
COMMA_PAUSED: tuple[tuple[str, str], ...] = (
    ("Hi robot,", "I have a question."), ("Thank you,", "that was fun."), ("Good morning,", "how are you?"),
    ("Hey Botson,", "can you sing?"), ("Well,", "I am not sure."),
)
"""A greeting, thanks, a name or 'well' and its comma, then the rest (v3, tuning part)."""
HELD_QUESTIONS: tuple[str, ...] = (
    "Are we friends?", "Did you sleep well?", "Will you sing with me?", "Does a spider have eight legs?",
    "How far away is the moon?", "When is your birthday?", "What does a bee eat?",
    "My tooth hurts today. What should I do?",
)
HELD_COMMA_PAUSED: tuple[tuple[str, str], ...] = (
    ("Hello,", "my name is Alex."), ("Thanks,", "that was really nice."), ("Excuse me,", "can you help me?"),
    ("Good evening Botson,", "I am back."), ("Sorry,", "I did not hear you."),
)
HELD_PREFIX = "held-"
ESPEAK_VOICES = (("espeak", "en-us", 165, 50), ("espeak-gb", "en-gb", 150, 40))
HELD_ESPEAK_VOICES = (("espeak-f", "en-us+f3", 170, 60), ("espeak-rp", "en-gb-x-rp", 155, 45))
QUIET_DB = -45.0


def espeak_ssml(text: str, voice: str, rate_wpm: int, pitch: int) -> Audio:
    """espeak-ng reading SSML markup (-m), at 16 kHz."""
    from botson.voice.tts import _espeak_wav

    cmd = ["espeak-ng", "-m", "--stdout", "-v", voice, "-s", str(rate_wpm), "-p", str(pitch)]
    run = subprocess.run(cmd, input=f"<speak>{text}</speak>".encode(), capture_output=True, timeout=30, check=True)
    return _espeak_wav(run.stdout).resampled(SPEECH_RATE_HZ)


def _levels_db(samples: np.ndarray, window: int = 160) -> np.ndarray:
    """Level of each 10 ms window, dBFS."""
    count = len(samples) // window
    rms = np.sqrt(np.mean(samples[: count * window].astype(np.float64).reshape(count, window) ** 2, axis=1))
    return 20 * np.log10(np.maximum(rms, 1e-6) / 32768)


def longest_gap_ms(audio: Audio) -> tuple[float, float]:
    """Start and end (ms) of the longest run of quiet 10 ms windows inside trimmed speech."""
    quiet = _levels_db(audio.samples) < QUIET_DB
    best, start = (0, 0), None
    for i, q in enumerate(np.append(quiet, False)):
        if q and start is None:
            start = i
        elif not q and start is not None:
            best, start = max(best, (start, i), key=lambda r: r[1] - r[0]), None
    return best[0] * 10.0, best[1] * 10.0


def _insert_silence(audio: Audio, near_ms: float, pause_ms: float) -> tuple[Audio, float]:
    """Silence of pause_ms at the quietest 20 ms within 100 ms of near_ms; and where it went (ms)."""
    levels = _levels_db(audio.samples)
    lo, hi = max(1, int((near_ms - 100) / 10)), min(len(levels) - 2, int((near_ms + 100) / 10))
    at = lo + int(np.argmin(levels[lo:hi] + levels[lo + 1 : hi + 1])) + 1 if hi > lo else int(near_ms / 10)
    cut = at * 160
    fade = np.linspace(1.0, 0.0, 80)
    head, tail = audio.samples[:cut].astype(np.float64), audio.samples[cut:].astype(np.float64)
    head[-80:] *= fade
    tail[:80] *= fade[::-1]
    gap = np.zeros(int(pause_ms * 16))
    return Audio(np.concatenate([head, gap, tail]).astype(np.int16), SPEECH_RATE_HZ), at * 10.0


def paused_espeak(head: str, rest: str, pause_ms: float, voice: tuple[str, str, int, int]) -> tuple[Audio, list]:
    """One espeak-ng sentence with an SSML break after the unfinished phrase; speech and its phrase bounds."""
    _, name, rate, pitch = voice
    audio = trim_silence(espeak_ssml(f'{head} <break time="{int(pause_ms)}ms"/> {rest}', name, rate, pitch))
    gap_start, gap_end = longest_gap_ms(audio)
    return audio, [(0.0, gap_start), (gap_end, audio.duration_ms)]


def paused_piper(tts: object, head: str, rest: str, pause_ms: float) -> tuple[Audio, list]:
    """One piper sentence with silence inserted where the unfinished phrase ends; speech and its phrase bounds."""
    def spoken_ms(text: str) -> float:
        return trim_silence(tts.synthesize(text).resampled(SPEECH_RATE_HZ)).duration_ms  # type: ignore[attr-defined]

    whole = trim_silence(tts.synthesize(f"{head} {rest}").resampled(SPEECH_RATE_HZ))  # type: ignore[attr-defined]
    head_ms, rest_ms = spoken_ms(head), spoken_ms(rest)
    # Each phrase alone is longer than inside the sentence (final lengthening): scale to the sentence.
    audio, at_ms = _insert_silence(whole, whole.duration_ms * head_ms / (head_ms + rest_ms), pause_ms)
    return audio, [(0.0, at_ms), (at_ms + pause_ms, audio.duration_ms)]


def _placed(speech: Audio, bounds: list) -> tuple[Audio, list[tuple[float, float]]]:
    """Lead and trailing silence around the speech; bounds shifted by the lead."""
    audio = Audio.concat([Audio.silence(LEAD_MS), speech, Audio.silence(TRAIL_MS)])
    return audio, [(round(a + LEAD_MS, 1), round(b + LEAD_MS, 1)) for a, b in bounds]


def default_dir() -> Path:
    """Where the set is cached: $BOTSON_HOME/testsets/turns-v4."""
    return data_dir() / "testsets" / VERSION


def _speeches(limit: int) -> list[tuple[str, str, str, Audio, list]]:
    """(id, voice, text, speech, bounds) for every item: the v1 paused and finished ones, short answers, held out;
    then v3's questions and comma pauses, tuning part then held out."""
    from botson.voice.tts import person_piper

    rng, piper = np.random.default_rng(20261216), person_piper()
    few = max(1, limit // 2)
    out = _paused(PAUSED[:limit] if limit else PAUSED, "", ESPEAK_VOICES, piper, rng)
    out += _finished(FINISHED[:limit] if limit else FINISHED, "done", ESPEAK_VOICES, piper)
    out += _finished(SHORT_ANSWERS[:few] if limit else SHORT_ANSWERS, "short", ESPEAK_VOICES, piper)
    out += _paused(HELD_PAUSED[:few] if limit else HELD_PAUSED, HELD_PREFIX, HELD_ESPEAK_VOICES, piper, rng)
    held = HELD_FINISHED[:few] if limit else HELD_FINISHED
    out += _finished(held, HELD_PREFIX + "done", HELD_ESPEAK_VOICES, piper)
    for prefix, questions, commas, voices in (("", QUESTIONS, COMMA_PAUSED, ESPEAK_VOICES),
                                             (HELD_PREFIX, HELD_QUESTIONS, HELD_COMMA_PAUSED, HELD_ESPEAK_VOICES)):
        out += _finished(questions[:few] if limit else questions, prefix + "ask", voices, piper)
        out += _paused(commas[:few] if limit else commas, prefix + "comma-", voices, piper, rng)
    return out


def _paused(texts: tuple, prefix: str, voices: tuple, piper: object, rng: np.random.Generator) -> list:
    """Each sentence with a pause inside: by espeak-ng (voices in turn) and by piper."""
    out = []
    for i, (head, rest) in enumerate(texts):
        voice = voices[i % len(voices)]
        pause_ms = float(rng.uniform(*PAUSE_RANGE_MS))
        out.append((f"{prefix}pause-{i:02d}-espeak", voice[0], f"{head} {rest}",
                    *paused_espeak(head, rest, pause_ms, voice)))
        pause_ms = float(rng.uniform(*PAUSE_RANGE_MS))
        out.append((f"{prefix}pause-{i:02d}-piper", "piper", f"{head} {rest}", *paused_piper(piper, head, rest, pause_ms)))
    return out


def _finished(texts: tuple, prefix: str, voices: tuple, piper: object) -> list:
    """Each finished turn by espeak-ng (voices in turn) and by piper."""
    from botson.voice.tts import EspeakTTS

    espeaks, out = [EspeakTTS(v, r, p) for _, v, r, p in voices], []
    for i, text in enumerate(texts):
        for name, tts in ((voices[i % 2][0], espeaks[i % 2]), ("piper", piper)):
            speech = trim_silence(tts.synthesize(text).resampled(SPEECH_RATE_HZ))  # type: ignore[attr-defined]
            out.append((f"{prefix}-{i:02d}-{name.split('-')[0]}", name, text, speech, [(0.0, speech.duration_ms)]))
    return out


def held_out(item_id: str) -> bool:
    """True for an item of the held-out part."""
    return item_id.startswith(HELD_PREFIX)


def build(folder: Path | None = None, limit: int = 0) -> tuple[Path, list[Item]]:
    """Generate the set (cached: a complete one is reused); limit: the first N paused and finished texts
    (and half as many short answers and held-out texts, at least one)."""
    folder = Path(folder) if folder else default_dir()
    items = load_manifest(folder, VERSION)
    if items and all((folder / f).is_file() for item in items for f in item.files.values()):
        return folder, items
    items = []
    for index, (item_id, voice, text, speech, bounds) in enumerate(_speeches(limit)):
        audio, phrases = _placed(speech, bounds)
        files = {}
        for condition, snr_db in CONDITIONS.items():
            noisy = audio if snr_db is None else add_noise(audio, phrases, snr_db, seed=1000 + index)
            files[condition] = f"{condition}/{item_id}.wav"
            write_wav(folder / files[condition], noisy)
        items.append(Item(item_id, voice, text, phrases, round(audio.duration_ms, 1), files))
    manifest = {"version": VERSION, "conditions": list(CONDITIONS), "items": [asdict(i) for i in items]}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return folder, items


def main(argv: list[str] | None = None) -> int:
    """Command line: build the set into the given folder or the default one."""
    args = sys.argv[1:] if argv is None else argv
    folder, items = build(Path(args[0]) if args else None)
    paused = sum(len(i.phrases_ms) > 1 for i in items)
    print(f"{len(items)} items ({paused} with a mid-sentence pause) x {len(CONDITIONS)} conditions in {folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
