"""The dialogue so far, fitted to a model's context window: oldest turns go first (or into a summary), the pre-prompt never.

A reply the person cut (barge-in) is kept as what they heard of it; a model is shown it marked as cut where it
stopped, or (a small model, which copies such a fragment as its next reply) not at all: see CUT_REPLIES. A reply
cut before the person heard a word of it, when they went on to something new (full duplex, past
ears.rejoin_within_ms), is kept the same way: their words, an empty reply, shown marked as UNANSWERED_NOTE.
"""

from __future__ import annotations

import math

from botson.brain.base import Message

CHARS_PER_TOKEN = 3.5
"""English averages about 4 characters a token; 3.5 errs on the safe side."""
TOKENS_PER_MESSAGE = 6
"""Chat-template overhead of one message (role markers), tokens."""
CUT_REPLIES = ("auto", "marked", "dropped")
"""brain.cut_replies: how a model is shown a reply the person cut: 'marked' (the heard words, then CUT_NOTE),
'dropped' (the exchange left out), 'auto' (dropped for a small model, marked for a capable one)."""
CUT_NOTE = "[the person interrupted here]"
"""Written after the heard words of a cut reply: the model sees that it was cut, and where."""
UNANSWERED_NOTE = "[the person spoke again before this reply began]"
"""A cut reply the person heard no word of, in place of its words: the model sees the question went unanswered."""
_SENTENCE_END = (".", "!", "?", "…")


def cut_marked(heard: str) -> str:
    """The heard words of a cut reply, with the mark that it was cut there ("That would be— [the person ...]");
    nothing heard: UNANSWERED_NOTE."""
    heard = heard.strip()
    if not heard:
        return UNANSWERED_NOTE
    if heard.endswith(_SENTENCE_END):
        return f"{heard} {CUT_NOTE}"
    return f"{heard.rstrip(',;:')}— {CUT_NOTE}"


def approx_tokens(message: Message) -> int:
    """A message's size in tokens, approximately (no tokenizer needed, any backend)."""
    return TOKENS_PER_MESSAGE + math.ceil(len(message.get("content", "")) / CHARS_PER_TOKEN)


class History:
    """User/assistant exchanges of one conversation."""

    def __init__(self) -> None:
        self.exchanges: list[tuple[Message, Message]] = []
        """What was said: for a cut reply, the words the person heard (the record's own words). Read it; change it
        only through the methods below."""
        self._marked: list[Message | None] = []
        """Beside each exchange: a cut reply as a model is shown it when marked (None: a whole reply)."""
        self._last_turn = -1
        """The turn of the newest exchange (-1: unknown)."""
        self.summary = ""
        """The model's summary of exchanges folded out of the list (see summary.py)."""

    def add(self, user_text: str, assistant_text: str, turn: int = -1) -> None:
        """Append one exchange."""
        self.exchanges.append(({"role": "user", "content": user_text},
                               {"role": "assistant", "content": assistant_text}))
        self._marked.append(None)
        self._last_turn = turn

    def amend_or_add(self, turn: int, user_text: str, assistant_text: str, marked_text: str = "") -> None:
        """Replace the reply of this turn's exchange if it is the newest one, else append the exchange.

        With marked_text the reply was cut: assistant_text is what the person heard, marked_text what a model
        is shown in its place (brain.cut_replies = 'marked')."""
        if not (self.exchanges and turn >= 0 and self._last_turn == turn):
            self.add(user_text, assistant_text, turn)
        self.exchanges[-1] = (self.exchanges[-1][0], {"role": "assistant", "content": assistant_text})
        self._marked[-1] = {"role": "assistant", "content": marked_text} if marked_text else None

    def drop_turn(self, turn: int) -> None:
        """Forget this turn's exchange if it is the newest one."""
        if self.exchanges and turn >= 0 and self._last_turn == turn:
            self.exchanges.pop()
            self._marked.pop()
            self._last_turn = -1

    def clear(self) -> None:
        """Forget everything: a new conversation starts from the pre-prompt."""
        self.exchanges = []
        self._marked = []
        self._last_turn = -1
        self.summary = ""

    def compact(self, count: int, summary: str) -> None:
        """Replace the oldest `count` exchanges by a summary of them (and of any earlier summary)."""
        self.exchanges = self.exchanges[count:]
        self._marked = self._marked[count:]
        self.summary = summary

    def shown(self, cut_replies: str = "marked") -> list[tuple[Message, Message]]:
        """The exchanges as a model is shown them: a cut reply marked, or ('dropped') its exchange left out."""
        pairs = zip(self.exchanges, self._marked, strict=True)  # both change only through History's methods
        return [(user_msg, marked or reply_msg) for (user_msg, reply_msg), marked in pairs
                if marked is None or cut_replies != "dropped"]

    def fit(self, prompt: list[Message], user: Message, context_tokens: int, reply_tokens: int,
            cut_replies: str = "marked") -> list[Message]:
        """Prompt, as many of the latest exchanges as fit (cut replies shown as cut_replies says), then the new
        utterance."""
        room = context_tokens - reply_tokens - sum(approx_tokens(m) for m in prompt) - approx_tokens(user)
        kept: list[Message] = []
        for user_msg, reply_msg in reversed(self.shown(cut_replies)):
            cost = approx_tokens(user_msg) + approx_tokens(reply_msg)
            if cost > room:
                break
            kept[:0] = [user_msg, reply_msg]
            room -= cost
        return [*prompt, *kept, _clipped(user, room)]


def _clipped(user: Message, room: int) -> Message:
    """The utterance, cut if even it alone would overflow the window (room < 0)."""
    if room >= 0:
        return user
    keep = max(int((approx_tokens(user) + room - TOKENS_PER_MESSAGE) * CHARS_PER_TOKEN), 200)
    return {"role": "user", "content": user["content"][-keep:]}
