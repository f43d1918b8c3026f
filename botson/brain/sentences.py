"""Split reply text into sentences as it streams, so the voice starts on the first one."""

from __future__ import annotations

import re

_BOUNDARY = re.compile(r"(?<=[.!?…])[\"')\]]*\s+(?=\S)")
"""End punctuation, closing quotes, then space before the next sentence."""
_ABBREVIATIONS = ("mr.", "mrs.", "ms.", "dr.", "e.g.", "i.e.", "etc.", "vs.", "st.")
MIN_SENTENCE_CHARS = 12
"""Shorter pieces ('Oh.') are joined to the next sentence so the voice isn't choppy."""


class SentenceSplitter:
    """Feed text pieces; take complete sentences out; flush the rest at the end."""

    def __init__(self) -> None:
        self._buffer = ""

    def feed(self, text: str) -> list[str]:
        """Add streamed text; return the sentences completed by it."""
        self._buffer += text
        sentences: list[str] = []
        start = 0
        for match in _BOUNDARY.finditer(self._buffer):
            candidate = self._buffer[start:match.start()].strip()
            if len(candidate) < MIN_SENTENCE_CHARS or candidate.lower().endswith(_ABBREVIATIONS):
                continue
            sentences.append(self._buffer[start:match.end()].strip())
            start = match.end()
        self._buffer = self._buffer[start:]
        return sentences

    def flush(self) -> list[str]:
        """Whatever is left, as a last sentence."""
        rest, self._buffer = self._buffer.strip(), ""
        return [rest] if rest else []


def split_sentences(text: str) -> list[str]:
    """All sentences of a finished text."""
    splitter = SentenceSplitter()
    return splitter.feed(text) + splitter.flush()
