"""Read a reply while it streams: the sentiment the moment it is known, the text sentence by sentence.

A tagged reply (`sad|Oh no.`, tagged.py) gives its sentiment at the bar and its text after it; a JSON
reply gives the sentiment when its value closes, and works whichever field comes first. Sentences are cleaned for speech as they
come; a reply whose Response holds nested JSON is left to the final parse.
The paper's sentiment letter glued to the end of the text is cut off the last
sentence. The final parse (parse_reply) still has the last word on the sentiment
when the stream never showed one.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

from botson.brain.gesture_field import read_gesture
from botson.brain.sentences import SentenceSplitter
from botson.brain.sentiment import glued_letter, read_sentiment
from botson.brain.speakable import has_words, is_placeholder, speakable
from botson.brain.tagged import may_become_tag, read_tag
from botson.profile import Profile

_RESPONSE_OPEN = re.compile(r"[\"']?\bresponse\b[\"']?\s*:\s*([\"'])", re.IGNORECASE)
_SENTIMENT_DONE = re.compile(r"[\"']?\bsentiment\b[\"']?\s*:\s*([\"'])((?:(?!\1).)*)\1", re.IGNORECASE)
_ESCAPES = {"n": " ", "t": " ", "r": " ", "b": "", "f": ""}


@dataclass(frozen=True)
class StreamedSentiment:
    """The sentiment field is complete (and the gesture field, for a profile that has one)."""

    name: str
    gesture: str = ""
    """The model's Gesture value: a library name, composed keyframes as JSON, or '' when none."""


@dataclass(frozen=True)
class StreamedSentence:
    """One complete, speakable sentence of the Response field (or the first clause of one)."""

    text: str
    clause: bool = False
    """True for a first clause handed out before its sentence ended: the rest of the sentence follows."""


def decode_partial(body: str, quote: str = '"') -> tuple[str, bool]:
    """Decode a JSON string body up to its closing quote; say whether it closed."""
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch == quote:
            return "".join(out), True
        if ch != "\\":
            out.append(ch)
            i += 1
            continue
        if i + 1 >= len(body):
            break
        nxt = body[i + 1]
        if nxt == "u":
            if i + 6 > len(body):
                break
            try:
                out.append(json.loads(f'"{body[i:i + 6]}"'))
            except ValueError:
                out.append(" ")
            i += 6
            continue
        out.append(_ESCAPES.get(nxt, nxt))
        i += 2
    return "".join(out), False


class ReplyStream:
    """Incremental reader of a reply, tagged or JSON (told apart by its first characters)."""

    def __init__(self, profile: Profile) -> None:
        self.profile = profile
        self.raw = ""
        self.sentiment: str | None = None
        self.response_closed = False
        self._spoken_chars = 0
        self._splitter = SentenceSplitter(profile.first_clause_chars)
        self._nested = False
        self.gesture: str | None = None
        """The Gesture field's value once complete (profiles with gesture_field)."""
        self._announced = False
        self._text_start: int | None = None
        """Tagged replies: where the spoken text starts in raw (None: not tagged, or not known yet)."""
        self._untagged = False
        """The reply's start is not a tag: it is read as JSON (or left to the final parse)."""
        self.cut_short = False
        """The stream stopped before the reply's end (max_tokens, or the brain's own caps): a tagged text's last
        piece may be unfinished (a JSON reply shows it by its open Response string)."""

    @property
    def tagged(self) -> bool:
        """True once the reply read as tagged: its text has no closing mark, the end of the stream closes it."""
        return self._text_start is not None

    def feed(self, delta: str) -> list[StreamedSentiment | StreamedSentence]:
        """Add a delta; return what became known."""
        self.raw += delta
        if not self.tagged and not self._untagged:
            self._tag()
        if self.sentiment is None and self._untagged:
            self._sentiment()
        found = self._announce()
        found.extend(self._new_sentences())
        return found + self._announce()  # the paper's letter at the end of the text

    def _announce(self, finished: bool = False) -> list[StreamedSentiment | StreamedSentence]:
        """The sentiment, once; for a gesture profile only when the Gesture is complete (or skipped)."""
        if self._announced or self.sentiment is None:
            return []
        if self.profile.gesture_field and self.gesture is None:
            self.gesture = read_gesture(self.raw)
            if self.gesture is None and not finished and not _RESPONSE_OPEN.search(self.raw):
                return []
        self._announced = True
        return [StreamedSentiment(self.sentiment, self.gesture or "")]

    def finish(self) -> list[StreamedSentiment | StreamedSentence]:
        """The stream ended: whatever sentence was still open (a cut-off reply) comes out."""
        if self.response_closed or self._nested or not (self.tagged or _RESPONSE_OPEN.search(self.raw)):
            return []
        self.response_closed = True
        found: list[StreamedSentiment | StreamedSentence] = [
            StreamedSentence(s) for s in self._clean(self._splitter.flush(), last=True)]
        return found + self._announce(finished=True)

    def _tag(self) -> None:
        """A tagged reply's sentiment once its bar has arrived (an unknown word: the fallback, at once, so the
        gesture still leads the voice); a start that cannot be a tag makes the reply JSON (or plain text)."""
        tag = read_tag(self.raw)
        if tag is None:
            self._untagged = not may_become_tag(self.raw)
            return
        self._text_start = tag.text_start
        self.sentiment = read_sentiment(tag.word, self.profile)[0] or self.profile.fallback_sentiment

    def _sentiment(self) -> None:
        """The sentiment, once its value's closing quote has arrived."""
        match = _SENTIMENT_DONE.search(self.raw)
        if match:
            self.sentiment, _ = read_sentiment(match.group(2), self.profile)

    def _new_sentences(self) -> list[StreamedSentence]:
        """Sentences of the Response field completed since the last call (the first clause marked as one)."""
        if self.response_closed or self._nested:
            return []
        if self._text_start is not None:
            text, closed = _tagged_text(self.raw[self._text_start:]), False
        else:
            opened = _RESPONSE_OPEN.search(self.raw) if self._untagged else None
            if not opened:
                return []
            text, closed = decode_partial(self.raw[opened.end():], opened.group(1))
        if text.lstrip().startswith("{"):
            self._nested = True  # JSON inside the Response string: the final parse unwraps it
            return []
        fresh = text[self._spoken_chars:]
        self._spoken_chars = len(text)
        pieces = self._clean(self._splitter.feed(fresh), last=False)
        sentences = [StreamedSentence(s, self._splitter.gave_clause) for s in pieces]
        if closed:
            self.response_closed = True
            sentences += [StreamedSentence(s) for s in self._clean(self._splitter.flush(), last=True)]
        return sentences

    def _clean(self, sentences: list[str], last: bool) -> list[str]:
        """Speakable sentences; the last one loses a glued sentiment letter."""
        out: list[str] = []
        for sentence in sentences:
            letter = None
            if last and sentence is sentences[-1]:
                sentence, letter = glued_letter(sentence, self.profile)
                letter = letter or self._lone_letter(sentence)
                if letter:
                    self.sentiment = self.sentiment or letter
            text = _with_clause_comma(speakable(sentence)[0], sentence)
            if has_words(text) and not self._lone_letter(text) and not is_placeholder(text):
                out.append(text)
        return out

    def _lone_letter(self, text: str) -> str | None:
        """The sentiment of a sentence that is only its letter ('a'), as the paper's format ends."""
        bare = text.strip(" .!()[]").lower()
        found = self.profile.sentiment(bare) if len(bare) == 1 else None
        return found.name if found else None


def _tagged_text(text: str) -> str:
    """A tagged reply's text as speech: line breaks and stray bars are spaces."""
    return text.replace("\n", " ").replace("|", " ")


def _with_clause_comma(text: str, piece: str) -> str:
    """A first clause keeps a comma at its end: piper then gives it the rising, continuing tune and the pause
    of a comma inside its sentence, not a sentence's final fall (docs/latency.md, "Session 5")."""
    if text and piece.rstrip().endswith((",", ";", ":")) and text[-1] not in ".!?,;:":
        return text + ","
    return text
