"""Read a sentiment from whatever a model wrote: a letter, a name, 'B)', 'b (happy)', a synonym."""

from __future__ import annotations

import re

from botson.profile import Profile

SYNONYMS = {
    "greeting": ("greet", "greetings", "hello", "hi", "hey", "welcome", "goodbye", "bye", "farewell", "wave"),
    "happy": ("happiness", "joy", "joyful", "glad", "excited", "excitement", "positive", "cheerful",
              "delighted", "pleased", "grateful", "thankful", "congratulations", "fun"),
    "sad": ("sadness", "sorry", "unhappy", "negative", "upset", "sympathy", "sympathetic", "empathy",
            "empathetic", "condolences", "grief", "disappointed", "comfort"),
    "serious": ("neutral", "informative", "informational", "calm", "thoughtful", "helpful", "factual",
                "concerned", "focused", "curious", "question", "help", "info"),
    "dance": ("dancing", "music", "party", "celebrate", "celebration", "groove", "boogie"),
}
"""Words small models use instead of the sentiment names; used only for names the profile has."""

_WORD = re.compile(r"[A-Za-z]+")
_GLUED = re.compile(
    r"(?:(?<=[.!?…,;:)\]\"'])\s+([A-Za-z])|(?<=[!?…])([A-Za-z])|\s[-–—|]\s*([A-Za-z])|\s*[(\[]\s*([A-Za-z])\s*[)\]])\s*[.!]?\s*$"
)
"""A lone letter at the very end, after punctuation, a dash or in brackets: 'See you! a', 'Hi (a)'."""


def _by_synonym(word: str, profile: Profile) -> str | None:
    """The profile sentiment a synonym stands for, if the profile has it."""
    for name, words in SYNONYMS.items():
        if word in words and profile.sentiment(name):
            return name
    return None


def read_sentiment(value: object, profile: Profile) -> tuple[str | None, bool]:
    """(sentiment name or None, whether it had to be interpreted rather than read as is)."""
    if not isinstance(value, str):
        value = "" if value is None else str(value)
    bare = value.strip().lower()
    exact = profile.sentiment(bare.strip("\"'"))
    if exact:
        return exact.name, bare not in (exact.name, exact.letter)
    words = [w.lower() for w in _WORD.findall(value)]
    for word in words:  # a full name anywhere: 'b (happy)' -> happy
        found = profile.sentiment(word)
        if found and len(word) > 1:
            return found.name, True
    for word in words:  # a lone letter: 'B)', '(b)', 'option b'
        found = profile.sentiment(word) if len(word) == 1 else None
        if found:
            return found.name, True
    for word in words:
        synonym = _by_synonym(word, profile)
        if synonym:
            return synonym, True
    return None, False


def glued_letter(text: str, profile: Profile) -> tuple[str, str | None]:
    """Split the paper's sentiment letter off the end of a reply: ('See you!', 'greeting') from 'See you! a'."""
    match = _GLUED.search(text)
    if not match:
        return text, None
    letter = next(g for g in match.groups() if g)
    found = profile.sentiment(letter)
    if found is None or found.letter != letter.lower():
        return text, None
    before = text[: match.start()].rstrip(" -–—|:")
    if not before.strip():
        return text, None
    return before, found.name
