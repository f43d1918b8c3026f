"""What a person said about themselves, kept for the conversation and put back in every prompt.

Facts come from two places: simple rules over the person's words for the
common cases (a name, where they are from, a pet, family, work, likes), and
the model's own `Remember` field when the profile's schema has one (same
inference, no extra call). A later fact of the same kind replaces the earlier
one (a changed name: the latest wins). The model's field is cleaned and capped:
a garbage or huge list cannot grow the prompt.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

from botson.brain.base import Message
from botson.brain.lenient import loads_lenient, object_span

MAX_FACTS = 12
"""Facts kept at most; the oldest noted ones go first (a name stays)."""
MAX_NOTED_PER_TURN = 3
"""Items taken from one reply's Remember field."""
MAX_FACT_CHARS = 80
"""Longer items are cut at a word boundary."""
WHO_UNKNOWN = "The person"
REMEMBER_FIELD = "Remember"
REMEMBER_SCHEMA: dict[str, Any] = {"type": "array", "items": {"type": "string", "maxLength": MAX_FACT_CHARS},
                                   "maxItems": MAX_NOTED_PER_TURN}
"""The reply schema's memory field: up to three short strings, after Response so speech is not delayed."""

_NAME = r"([A-Z][a-zA-Z'-]{1,20})"
_NOT_NAMES = frozenset({
    "sorry", "fine", "good", "great", "okay", "ok", "here", "back", "not", "so", "very", "just", "also",
    "really", "actually", "a", "an", "the", "from", "in", "at", "going", "feeling", "happy", "sad", "tired",
    "hungry", "glad", "busy", "new", "botson", "robot", "well", "done", "ready", "afraid", "sure", "learning"})
_RELATIVES = ("daughter", "son", "wife", "husband", "partner", "brother", "sister", "mother", "father", "mom",
              "mum", "dad", "grandmother", "grandfather", "grandma", "grandpa", "friend", "boyfriend",
              "girlfriend", "baby", "uncle", "aunt", "cousin")
_PETS = ("dog", "cat", "puppy", "kitten", "rabbit", "hamster", "parrot", "fish", "horse", "bird", "turtle")
_REST = r"([^.,!?;]{2,40})"
_PET = f"(?i:{'|'.join(_PETS)})"
_RELATIVE = f"(?i:{'|'.join(_RELATIVES)})"
_CALLED = r"(?i:,?\s+(?:is called\s+|called\s+|named\s+)?)"
_RULES: list[tuple[str, re.Pattern[str], str]] = [
    ("name", re.compile(rf"(?i:\b(?:my (?:real |actual |full )?name is|my name's|call me|this is)\s+"
                        rf"(?:really\s+|actually\s+)?){_NAME}"), "{0}"),
    ("name", re.compile(rf"(?i:\b(?:I'm|I am)\s+(?:really\s+|actually\s+)?){_NAME}(?=$|[\s,.!?])"),
     "{0}"),
    ("pet", re.compile(rf"(?i:\b(?:have|got) an? )({_PET})(?i: (?:called|named)\s+){_NAME}"),
     "{who}'s {0} is called {1}"),
    ("pet", re.compile(rf"(?i:\bmy )({_PET}){_CALLED}{_NAME}"), "{who}'s {0} is called {1}"),
    ("family", re.compile(rf"(?i:\bmy )({_RELATIVE}){_CALLED}{_NAME}"), "{who}'s {0} is called {1}"),
    ("job", re.compile(rf"\b(?:I work as|my job is|I'm working as)\s+{_REST}", re.I), "{who} works as {0}"),
    ("from", re.compile(rf"\bI(?:'m| am| come) from\s+{_REST}", re.I), "{who} is from {0}"),
    ("lives", re.compile(rf"\bI live in\s+{_REST}", re.I), "{who} lives in {0}"),
    ("studies", re.compile(rf"\bI(?:'m| am)? stud(?:y|ying)\s+{_REST}", re.I), "{who} studies {0}"),
    ("plays", re.compile(rf"\bI play\s+{_REST}", re.I), "{who} plays {0}"),
    ("likes", re.compile(rf"\bI (?:really )?(?:love|like|enjoy)\s+{_REST}", re.I), "{who} likes {0}"),
    ("doing", re.compile(rf"\b(?:I want to|I'd like to|let's|we are going to) do\s+{_REST}\s+with you", re.I),
     "today {who} wants to do {0} with you"),
]
"""(kind, pattern, phrase): the person's words that state a fact, and the note it becomes."""
_KEYED_KINDS = ("pet", "family")
"""Kinds where the first group is part of the key (one dog and one cat, each with its name)."""


_QUESTIONS: list[tuple[str, re.Pattern[str]]] = [
    ("name", re.compile(r"\b(?:what(?:'s| is) my name|(?:know|remember) my name|who am i|who are you talking to)\b")),
    ("pet:", re.compile(rf"\b(?:name of my|my) ({'|'.join(_PETS)})(?:'s name| called| named|\b)")),
    ("family:", re.compile(rf"\b(?:name of my|my) ({'|'.join(_RELATIVES)})(?:'s name| called| named|\b)")),
    ("job", re.compile(r"\b(?:my job|what do i do for (?:a )?(?:living|work)|what(?:'s| is) my work)\b")),
    ("from", re.compile(r"\bwhere (?:am i|do i come) from\b")),
    ("lives", re.compile(r"\bwhere do i live\b")),
    ("studies", re.compile(r"\bwhat (?:subject )?do i study\b")),
    ("plays", re.compile(r"\b(?:what|which) (?:\w+ )?do i play\b")),
    ("likes", re.compile(r"\bwhat (?:kind of |sort of )?(?:\w+ )?do i (?:like|love|enjoy)\b")),
    ("doing", re.compile(r"\bwhat are we doing\b")),
]
"""(fact key or key prefix, question): a person asking back for what they told."""
_SECOND_PERSON = (("{who}'s", "your"), ("{who} works", "you work"), ("{who} is", "you are"), ("{who} lives", "you live"),
                  ("{who} studies", "you study"), ("{who} plays", "you play"), ("{who} likes", "you like"),
                  ("{who} wants", "you want"), ("with you", "with me"))
MAX_QUESTION_WORDS = 10
"""Longer utterances say more than a question about a fact: the model answers them."""


def facts_in(text: str) -> list[tuple[str, str]]:
    """(key, phrase) for each fact the rules find in one utterance, in order."""
    found: list[tuple[str, str]] = []
    for kind, pattern, phrase in _RULES:
        for match in pattern.finditer(text):
            groups = [g.strip() for g in match.groups()]
            if kind == "name" and groups[-1].lower() in _NOT_NAMES:
                continue
            key = f"{kind}:{groups[0].lower()}" if kind in _KEYED_KINDS else kind
            values = [g.lower() if i == 0 and kind in _KEYED_KINDS else g for i, g in enumerate(groups)]
            found.append((key, phrase.format(*values, who="{who}")))
    return found


def clean_noted(value: Any) -> list[str]:
    """The model's Remember field as at most three short, speakable facts (garbage dropped)."""
    items = [value] if isinstance(value, str) else value if isinstance(value, list) else []
    out: list[str] = []
    for item in items[:50]:
        if not isinstance(item, str):
            continue
        text = " ".join(re.sub(r"[^\w\s'.,:-]", " ", item).split()).strip(" .,:-")
        if len(re.findall(r"[A-Za-z]{2,}", text)) < 2 or len(set(text.lower())) < 5:
            continue  # one word, or no letters at all, says nothing
        if len(text) > MAX_FACT_CHARS:
            text = text[:MAX_FACT_CHARS].rsplit(" ", 1)[0]
        if text.lower() not in {o.lower() for o in out}:
            out.append(text)
        if len(out) == MAX_NOTED_PER_TURN:
            break
    return out


class Memory:
    """Facts about the person, newest kind-by-kind; `note()` is what goes back into the prompt."""

    def __init__(self, facts: Iterable[tuple[str, str]] = ()) -> None:
        self.facts: dict[str, str] = {}
        for key, phrase in facts:
            self.put(key, phrase)

    def put(self, key: str, phrase: str) -> None:
        """Keep one fact; a fact of the same key replaces the old one and moves to the end."""
        self.facts.pop(key, None)
        self.facts[key] = phrase
        while len(self.facts) > MAX_FACTS:
            oldest = next(k for k in self.facts if k != "name")
            del self.facts[oldest]

    def hear(self, text: str) -> None:
        """Take the facts the rules find in the person's words."""
        for key, phrase in facts_in(text):
            self.put(key, phrase)

    def note_from_model(self, value: Any) -> None:
        """Take the model's Remember field, cleaned and capped."""
        known = {p.lower() for p in self.facts.values()}
        for text in clean_noted(value):
            if text.lower() not in known:
                self.put(f"noted:{text.lower()}", text)

    def answer(self, text: str) -> str:
        """The reply from memory when the person only asks back for a fact it holds ('What's my name?'), else ''."""
        asked = text.lower().replace("’", "'")
        if len(asked.split()) > MAX_QUESTION_WORDS or not ("?" in asked or asked.startswith(("what", "who", "where",
                                                                                         "which", "do you"))):
            return ""
        for key, question in _QUESTIONS:
            match = question.search(asked)
            wanted = key + (match.group(1) if match and match.groups() else "")
            if match and wanted in self.facts:
                return _sentence(_you(wanted, self.facts[wanted]))
        return ""

    def clear(self) -> None:
        """Forget everything (a new conversation)."""
        self.facts = {}

    def note(self) -> str:
        """A few short sentences for the prompt ('You are talking with Priya. Priya's cat is ...'), or ''."""
        name = self.facts.get("name", "")
        lines = [f"You are talking with {name}."] if name else []
        who = name or WHO_UNKNOWN
        lines += [_sentence(p.replace("{who}", who)) for k, p in self.facts.items() if k != "name"]
        return " ".join(lines)

    def items(self) -> list[tuple[str, str]]:
        """(key, phrase) pairs, oldest first (for storing)."""
        return list(self.facts.items())


def _you(key: str, phrase: str) -> str:
    """A fact said back to the person ('Priya' → 'your name is Priya'; "{who}'s dog is ..." → 'your dog is ...')."""
    if key == "name":
        return f"your name is {phrase}"
    for third, second in _SECOND_PERSON:
        phrase = phrase.replace(third, second)
    return phrase


def _sentence(phrase: str) -> str:
    """A fact as a sentence: capital first letter, full stop."""
    phrase = phrase.strip()
    return phrase[:1].upper() + phrase[1:] + ("" if phrase.endswith((".", "!", "?")) else ".")


def with_note(messages: list[Message], note: str) -> list[Message]:
    """The messages with the memory note as a system message just before the person's latest words.

    Late, not in the first system message: a note that changes would otherwise
    invalidate the whole cached pre-prompt of an in-process model each turn."""
    if not note:
        return messages
    return [*messages[:-1], {"role": "system", "content": note}, messages[-1]]


def noted_field(raw: str, field_name: str) -> Any:
    """The memory field of a raw reply (any case of its name), or None."""
    span = object_span(raw or "")
    if span is None:
        return None
    data, _ = loads_lenient(raw[span[0]:span[1]], span[2])
    if not data:
        return None
    wanted = field_name.lower()
    return next((v for k, v in data.items() if str(k).lower() == wanted), None)
