"""What counts as the robot saying a sentence again, as the person hears it, and how it is said afresh.

The voice is handed pieces of text as they stream, and a piece can hold several
sentences ("I'm sorry. I'm sorry." arrives as one piece: short sentences are
joined so the voice isn't choppy). The person hears sentences, not pieces, so a
repeat is judged sentence by sentence (`heard_sentences`): every full stop,
question or exclamation mark ends one, however short it is, except after an
abbreviation ("Dr."). Two sentences are the same when their words are
(`sentence_key`: case, punctuation and spacing aside), and a sentence was
heard already when an earlier one held it as a clause ("Sorry, I'm sorry. I'm
sorry." says "I'm sorry" twice). The word budget drops a sentence already
heard in this reply or in the robot's recent replies (`RecentSentences`), and
the eval counts repeats with the same functions, so the check and what is
spoken agree.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Iterable

RECENT_REPLIES = 20
"""Replies whose sentences are not said again: a few minutes of conversation (and the memory it takes is bounded)."""
_SENTENCE_END = re.compile(r"[.!?…]+[\"')\]]*(?:\s+|$)|(?<=[a-z])[.!?]+(?=[A-Z][a-z])")
"""End punctuation and closing quotes, then space or the end; or a full stop glued to the next sentence ('no.Yes')."""
_CLAUSE_END = re.compile(r"[,;:.!?…]+")
"""Where a clause ends inside a sentence."""
_ABBREVIATIONS = frozenset({"mr", "mrs", "ms", "dr", "st", "prof", "mt", "vs", "etc", "e.g", "i.e", "jr", "sr"})
"""Words whose full stop does not end a sentence."""
SAID_AGAIN = ("As I said, {}", "Like I said, {}", "Yes, {}", "I remember: {}")
"""Ways to say a sentence again that the person hears as new words (an answer asked for twice)."""
_PLAIN_WORDS = ("your you you're it it's that that's this the a an my we he she they there what how "
                "yes no oh ok okay sure here let's")
_PLAIN_STARTS = frozenset(_PLAIN_WORDS.split())
"""First words written small after 'As I said, ' (a name or 'I' keeps its capital)."""


def heard_sentences(text: str) -> list[str]:
    """The sentences of a text as the person hears them: split at every sentence end, however short."""
    sentences: list[str] = []
    start = 0
    for match in _SENTENCE_END.finditer(text):
        piece = text[start:match.end()].strip()
        last = piece.split()[-1].lower().rstrip(".") if piece.split() else ""
        if piece.endswith(".") and last.lstrip("\"'([") in _ABBREVIATIONS:
            continue
        sentences.append(piece)
        start = match.end()
    rest = text[start:].strip()
    return [s for s in [*sentences, rest] if sentence_key(s)]


def sentence_key(sentence: str) -> str:
    """A sentence compared without case, punctuation or spacing ('I'm sorry!' is 'i m sorry')."""
    return " ".join(re.sub(r"[^\w ]", " ", sentence.lower()).split())


def said_keys(sentence: str) -> set[str]:
    """What a sentence makes heard: its own key and those of its clauses of two words or more.

    "Sorry, I'm sorry." makes "I'm sorry" heard: a later "I'm sorry." is heard again."""
    clauses = {sentence_key(c) for c in _CLAUSE_END.split(sentence)}
    return {sentence_key(sentence), *(c for c in clauses if len(c.split()) >= 2)}


def keys_of(texts: Iterable[str]) -> set[str]:
    """What every heard sentence of the texts made heard (sentences and their clauses)."""
    return {key for text in texts for s in heard_sentences(text) for key in said_keys(s)}


def said_afresh(sentence: str, said: set[str] | frozenset[str]) -> str:
    """The sentence, or the first way of saying it again that was not said yet ('' when all were)."""
    if sentence_key(sentence) not in said:
        return sentence
    first_word = sentence.split()[0].lower() if sentence.split() else ""
    lowered = sentence[:1].lower() + sentence[1:] if first_word in _PLAIN_STARTS else sentence
    for form in SAID_AGAIN:
        again = form.format(lowered)
        if sentence_key(again) not in said:
            return again
    return ""


class RecentSentences:
    """The sentence keys of the robot's last RECENT_REPLIES replies."""

    def __init__(self, replies: int = RECENT_REPLIES) -> None:
        self._replies: deque[set[str]] = deque(maxlen=replies)

    def add_reply(self, spoken: Iterable[str]) -> None:
        """Remember what one used reply said (its pieces as handed to the voice)."""
        self._replies.append(keys_of(spoken))

    def keys(self) -> frozenset[str]:
        """Every sentence key said in the recent replies."""
        return frozenset().union(*self._replies) if self._replies else frozenset()

    def clear(self) -> None:
        """A new conversation: nothing said yet."""
        self._replies.clear()
