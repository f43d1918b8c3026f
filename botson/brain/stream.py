"""Read a reply while it streams: the sentiment the moment it is known, the text sentence by sentence."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

from botson.brain.sentences import SentenceSplitter
from botson.profile import Profile

_RESPONSE_OPEN = re.compile(r'["\']?response["\']?\s*:\s*"', re.IGNORECASE)
_SENTIMENT_DONE = re.compile(r'["\']?sentiment["\']?\s*:\s*"([^"]*)"', re.IGNORECASE)


@dataclass(frozen=True)
class StreamedSentiment:
    """The sentiment field is complete."""

    name: str


@dataclass(frozen=True)
class StreamedSentence:
    """One complete sentence of the Response field."""

    text: str


def _decode_partial(body: str) -> tuple[str, bool]:
    """Decode a JSON string body up to its closing quote; say whether it closed."""
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch == '"':
            return "".join(out), True
        if ch == "\\":
            if i + 1 >= len(body):
                break
            nxt = body[i + 1]
            if nxt == "u":
                if i + 6 > len(body):
                    break
                try:
                    out.append(json.loads(f'"{body[i:i + 6]}"'))
                except json.JSONDecodeError:
                    out.append(body[i:i + 6])
                i += 6
                continue
            out.append({"n": " ", "t": " ", "r": " "}.get(nxt, nxt))
            i += 2
            continue
        out.append(ch)
        i += 1
    return "".join(out), False


class ReplyStream:
    """Incremental reader of a JSON reply; the final parse (parse_reply) has the last word."""

    def __init__(self, profile: Profile) -> None:
        self.profile = profile
        self.raw = ""
        self.sentiment: str | None = None
        self._spoken_chars = 0
        self._splitter = SentenceSplitter()
        self.response_closed = False

    def feed(self, delta: str) -> list[StreamedSentiment | StreamedSentence]:
        """Add a delta; return what became known."""
        self.raw += delta
        found: list[StreamedSentiment | StreamedSentence] = []
        if self.sentiment is None:
            match = _SENTIMENT_DONE.search(self.raw)
            if match:
                named = self.profile.sentiment(match.group(1).strip("() "))
                if named is None:
                    words = re.findall(r"[a-zA-Z]+", match.group(1))
                    named = next((self.profile.sentiment(w) for w in words if self.profile.sentiment(w)), None)
                if named is not None:
                    self.sentiment = named.name
                    found.append(StreamedSentiment(named.name))
        found.extend(StreamedSentence(s) for s in self._new_sentences())
        return found

    def _new_sentences(self) -> list[str]:
        """Sentences of the Response field completed since the last call."""
        if self.response_closed:
            return []
        opened = _RESPONSE_OPEN.search(self.raw)
        if not opened:
            return []
        text, closed = _decode_partial(self.raw[opened.end():])
        fresh = text[self._spoken_chars:]
        self._spoken_chars = len(text)
        sentences = self._splitter.feed(fresh)
        if closed:
            self.response_closed = True
            sentences += self._splitter.flush()
        return sentences
