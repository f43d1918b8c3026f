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
from botson.brain.memory_recall import (
    NAME_CUE,
    find_fact,
    find_statement,
    is_ask_back,
    to_second_person,
    wanted_keys,
)
from botson.brain.memory_rules import facts_in, statements_in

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

MAX_STATEMENTS = 10
"""The person's own sentences about themselves kept for answering questions (the newest)."""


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
        self.statements: list[str] = []
        """What the person said about themselves in this conversation (for answers, not for the prompt)."""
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
        self.statements = [*self.statements, *statements_in(text)][-MAX_STATEMENTS:]

    def note_from_model(self, value: Any) -> None:
        """Take the model's Remember field, cleaned and capped."""
        known = {p.lower() for p in self.facts.values()}
        for text in clean_noted(value):
            if text.lower() not in known:
                self.put(f"noted:{text.lower()}", text)

    def answer(self, text: str) -> str:
        """The reply from memory when the person only asks back for something they told ('What's my name?'), else ''."""
        asked = text.lower().replace("’", "'")
        if not is_ask_back(asked):
            return ""
        facts = dict(self.facts)  # what the same words tell first: "My name is Dave now. What's my name?"
        for key, phrase in facts_in(text):
            facts.pop(key, None)
            facts[key] = phrase
        found = find_fact(facts, wanted_keys(asked))
        if found and _denied(found[1], asked):
            return ""  # "It's Dave, not Pete. What's my name?": a correction the rules can't read; the model answers
        statement = find_statement([*self.statements, *statements_in(text)], asked)
        if found and found[0].startswith(("family:", "pet:")) and not NAME_CUE.search(asked) and statement:
            return _sentence(to_second_person(statement))  # 'What does my wife do?': what was said about her
        if found:
            return _sentence(_you(*found))
        return _sentence(to_second_person(statement)) if statement else ""

    def clear(self) -> None:
        """Forget everything (a new conversation)."""
        self.facts = {}
        self.statements = []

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


def _denied(phrase: str, asked: str) -> bool:
    """True when the same words deny the kept fact ('not Pete', 'isn't Pete'): it may be wrong now."""
    value = phrase.replace("{who}", "").strip().lower()
    last = value.split()[-1].strip(".,!?") if value.split() else ""
    return bool(last) and re.search(rf"(?:\bnot|n't|\bno longer)\s+(?:\w+\s+)?{re.escape(last)}\b", asked) is not None


def _you(key: str, phrase: str) -> str:
    """A fact said back to the person ('Priya' → 'your name is Priya'; "{who}'s dog is ..." → 'your dog is ...')."""
    if key == "name":
        return f"your name is {phrase}"
    phrase = phrase.replace("{who}'s", "your").replace("with you", "with me")
    return re.sub(r"\{who\} (\w+)", lambda m: "you " + _plain_verb(m.group(1)), phrase)


def _plain_verb(verb: str) -> str:
    """The verb after 'you': is → are, has → have, studies → study, works → work."""
    irregular = {"is": "are", "has": "have", "was": "were"}
    if verb in irregular:
        return irregular[verb]
    if verb.endswith("ies"):
        return verb[:-3] + "y"
    if verb.endswith(("ches", "shes", "sses", "xes")):
        return verb[:-2]
    return verb[:-1] if verb.endswith("s") and not verb.endswith("ss") else verb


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
