"""Scripted duplex turns: the robot's replies (piper) and the person's interruptions (espeak-ng).

Both voices are brought to the same speech level (LEVEL_DB), so an echo gain of 1.0
makes the robot's echo as loud at the mic as the person. Each turn is rendered on one
room clock: a lead-in, the reply, a tail; in a barge-in turn the person starts talking
at a seeded point inside the reply.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from botson.audio import SPEECH_RATE_HZ, Audio, float_to_int16

LEVEL_DB = -26.0
"""RMS level of both voices as they reach the mic at echo gain 1.0, dBFS (peaks stay unclipped)."""
LEAD_MS, TAIL_MS = 300.0, 1200.0
"""Silence before each reply and after it, milliseconds."""

REPLIES = (
    "Hello there! I am Botson, and I am very happy to meet you today.",
    "The weather looks lovely this afternoon, so a short walk outside might be nice.",
    "I can tell you a story about a little robot who learned to dance in the rain.",
    "That is a great question. Let me think about it for a moment before I answer.",
    "Music always makes me want to wave my arms and tap my feet along with the beat.",
    "Thank you for talking with me. I hope the rest of your day goes really well.",
)
"""What the robot says (long enough for a person to cut in)."""
INTERRUPTIONS = (
    "Wait, stop for a second please.",
    "Sorry, what time is it now?",
    "Can you tell me a joke instead?",
    "Hold on, I have a question.",
    "No, play some music for me.",
)
"""What the person says over the robot."""


@dataclass(frozen=True)
class Turn:
    """One scripted turn on the room's clock (milliseconds from the turn's start)."""

    reply: Audio
    reply_at_ms: float
    person: Audio | None
    """The interruption, or None in a turn where the person stays quiet."""
    person_text: str
    person_at_ms: float

    @property
    def duration_ms(self) -> float:
        """The turn's length: lead-in, reply, tail (or the interruption's end, if later)."""
        end = self.reply_at_ms + self.reply.duration_ms + TAIL_MS
        if self.person is not None:
            end = max(end, self.person_at_ms + self.person.duration_ms + TAIL_MS)
        return end


def at_level(audio: Audio, level_db: float = LEVEL_DB) -> Audio:
    """The audio at 16 kHz scaled to an RMS level in dBFS."""
    samples = audio.resampled(SPEECH_RATE_HZ).samples.astype(np.float64)
    rms = float(np.sqrt(np.mean(samples**2))) or 1.0
    return Audio(float_to_int16(samples * (32768.0 * 10 ** (level_db / 20)) / rms / 32768.0), SPEECH_RATE_HZ)


@functools.cache
def robot_reply(index: int, voice: str = "piper") -> Audio:
    """The index-th reply in the robot's voice, trimmed and levelled: piper (a seeded voice of its own, so the reply
    is the same whatever was synthesised before it, in every process), or with voice 'espeak' espeak-ng's."""
    from botson.ears.testset import trim_silence
    from botson.voice.tts import EspeakTTS, person_piper

    tts = person_piper() if voice == "piper" else EspeakTTS()
    return at_level(trim_silence(tts.synthesize(REPLIES[index % len(REPLIES)])))  # type: ignore[attr-defined]


@functools.cache
def person_phrase(index: int) -> Audio:
    """The index-th interruption in one of the espeak-ng test voices, trimmed and levelled."""
    from botson.ears.testset import ESPEAK_VOICES, trim_silence
    from botson.voice.tts import EspeakTTS

    _, voice, rate, pitch = ESPEAK_VOICES[index % len(ESPEAK_VOICES)]
    text = INTERRUPTIONS[index % len(INTERRUPTIONS)]
    return at_level(trim_silence(EspeakTTS(voice, rate, pitch).synthesize(text)))


def scripted_turn(index: int, barge_in: bool, rng: np.random.Generator) -> Turn:
    """Turn number index: a reply, and in a barge-in turn an interruption 0.8 s to 2.5 s into it."""
    reply = robot_reply(index)
    if not barge_in:
        return Turn(reply, LEAD_MS, None, "", 0.0)
    latest_ms = max(900.0, min(2500.0, reply.duration_ms - 800.0))
    onset_ms = LEAD_MS + float(rng.uniform(800.0, latest_ms))
    return Turn(reply, LEAD_MS, person_phrase(index), INTERRUPTIONS[index % len(INTERRUPTIONS)], onset_ms)


def cough(seed: int = 5) -> Audio:
    """A 400 ms cough: a loud burst of shaped noise, no pitch."""
    rng = np.random.default_rng(seed)
    t = np.arange(6400) / SPEECH_RATE_HZ
    burst = rng.normal(0, 1, 6400) * np.exp(-t / 0.12) * (1 - np.exp(-t / 0.01))
    return at_level(Audio((burst * 1000).astype(np.int16), SPEECH_RATE_HZ), -20.0)


def door(seed: int = 9) -> Audio:
    """A door closing: a low thud and a rattle, 150 ms."""
    t = np.arange(2400) / SPEECH_RATE_HZ
    thud = np.sin(2 * np.pi * 70 * t) * np.exp(-t / 0.04) + np.random.default_rng(seed).normal(0, 0.3, 2400) * np.exp(-t / 0.02)
    return at_level(Audio((thud * 1000).astype(np.int16), SPEECH_RATE_HZ), -15.0)


def short_word(index: int = 2) -> Audio:
    """200 ms of a spoken word: voiced, but too short to be a barge-in."""
    return Audio(person_phrase(index).samples[3200:6400], SPEECH_RATE_HZ)


NOISES = {"cough": cough, "door": door, "short word": short_word}
"""Sounds that must not stop the robot, by name."""
