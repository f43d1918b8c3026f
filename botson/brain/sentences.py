"""Split reply text into sentences as it streams, so the voice starts on the first one."""

from __future__ import annotations

import re

_BOUNDARY = re.compile(r"(?<=[.!?…])[\"')\]]*\s+(?=\S)")
"""End punctuation, closing quotes, then space before the next sentence."""
_ENDS_NOW = re.compile(r"(?:(?<=[A-Za-z])[!?]|(?<=[a-z]{2})\.)$")
"""A sentence end at the end of what streamed so far that nothing after it can undo: '!' or '?' after a
letter, '.' after a word (not a digit: '3.5'); the sentence goes to the voice without waiting for the
next token (abbreviations still wait)."""
_CLAUSE_ENDS_NOW = re.compile(r"(?<=[A-Za-z][,;:])$")
"""A comma (semicolon, colon) after a letter at the end of the stream so far: the clause is over ('8,849' waits)."""
_ABBREVIATIONS = ("mr.", "mrs.", "ms.", "dr.", "e.g.", "i.e.", "etc.", "vs.", "st.")
MIN_SENTENCE_CHARS = 12
"""Shorter pieces ('Oh.') are joined to the next sentence so the voice isn't choppy."""
_CLAUSE_END = re.compile(r"(?<=[,;:])\s+(?=\S)|\s+(?=[—–-]\s)")
"""A comma, semicolon or colon then space, or the space before a dash: where a first clause may end."""
MIN_CLAUSE_WORDS = 1
"""A first clause is handed to the voice with at least this many words (and first_clause_chars). piper puts
the same pause at the comma whether the clause is synthesised alone or inside its sentence (230 vs 290 ms
after "Oh,", 270 vs 280 after a long clause; docs/latency.md, "Session 5"), so even "Oh," may go first."""


class SentenceSplitter:
    """Feed text pieces; take complete sentences out; flush the rest at the end.

    With first_clause_chars, the reply's first piece ends at the first clause boundary
    past that many characters, so the voice starts before the first sentence is complete."""

    def __init__(self, first_clause_chars: int = 0) -> None:
        self._buffer = ""
        self.first_clause_chars = first_clause_chars
        self._emitted = False
        self.gave_clause = False
        """True when the last feed() returned the reply's first clause (its sentence goes on)."""

    def feed(self, text: str) -> list[str]:
        """Add streamed text; return the sentences (or the first clause) completed by it."""
        self._buffer += text
        sentences = self._sentences()
        self.gave_clause = False
        if not sentences and not self._emitted and self.first_clause_chars:
            sentences = self._first_clause()
            self.gave_clause = bool(sentences)
        self._emitted = self._emitted or bool(sentences)
        return sentences

    def _first_clause(self) -> list[str]:
        """The reply's first clause, if one is complete and long enough."""
        for match in [*_CLAUSE_END.finditer(self._buffer), *_CLAUSE_ENDS_NOW.finditer(self._buffer)]:
            clause = self._buffer[: match.start()].strip()
            if len(clause) >= self.first_clause_chars and len(clause.split()) >= MIN_CLAUSE_WORDS:
                self._buffer = self._buffer[match.end():]
                return [clause]
        return []

    def _sentences(self) -> list[str]:
        """Complete sentences at the head of the buffer."""
        sentences: list[str] = []
        start = 0
        for match in _BOUNDARY.finditer(self._buffer):
            candidate = self._buffer[start:match.start()].strip()
            if len(candidate) < self._shortest(sentences) or _ends_in_abbreviation(candidate):
                continue
            sentences.append(self._buffer[start:match.end()].strip())
            start = match.end()
        rest = self._buffer[start:].strip()
        if len(rest) >= self._shortest(sentences) and _ENDS_NOW.search(rest) and not _ends_in_abbreviation(rest):
            sentences.append(rest)
            start = len(self._buffer)
        self._buffer = self._buffer[start:]
        return sentences

    def _shortest(self, found: list[str]) -> int:
        """Characters a sentence needs to go alone: a reply's first one as few as its first clause ('Goodbye!',
        'I see.' start the voice like 'Oh,' does); later ones MIN_SENTENCE_CHARS, so the voice isn't choppy."""
        first = not self._emitted and not found and self.first_clause_chars
        return min(self.first_clause_chars, MIN_SENTENCE_CHARS) if first else MIN_SENTENCE_CHARS

    def flush(self) -> list[str]:
        """Whatever is left, as a last sentence."""
        rest, self._buffer = self._buffer.strip(), ""
        return [rest] if rest else []


def _ends_in_abbreviation(text: str) -> bool:
    """True when the last word is an abbreviation ('Dr.'), not a word that ends like one ('first.')."""
    words = text.lower().split()
    return bool(words) and words[-1].lstrip("\"'([") in _ABBREVIATIONS


def split_sentences(text: str) -> list[str]:
    """All sentences of a finished text."""
    splitter = SentenceSplitter()
    return splitter.feed(text) + splitter.flush()
