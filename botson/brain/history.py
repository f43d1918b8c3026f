"""The dialogue so far, fitted to a model's context window: oldest turns go first (or into a summary), the pre-prompt never."""

from __future__ import annotations

import math

from botson.brain.base import Message

CHARS_PER_TOKEN = 3.5
"""English averages about 4 characters a token; 3.5 errs on the safe side."""
TOKENS_PER_MESSAGE = 6
"""Chat-template overhead of one message (role markers), tokens."""


def approx_tokens(message: Message) -> int:
    """A message's size in tokens, approximately (no tokenizer needed, any backend)."""
    return TOKENS_PER_MESSAGE + math.ceil(len(message.get("content", "")) / CHARS_PER_TOKEN)


class History:
    """User/assistant exchanges of one conversation."""

    def __init__(self) -> None:
        self.exchanges: list[tuple[Message, Message]] = []
        self._last_turn = -1
        """The turn of the newest exchange (-1: unknown)."""
        self.summary = ""
        """The model's summary of exchanges folded out of the list (see summary.py)."""

    def add(self, user_text: str, assistant_text: str, turn: int = -1) -> None:
        """Append one exchange."""
        self.exchanges.append(({"role": "user", "content": user_text},
                               {"role": "assistant", "content": assistant_text}))
        self._last_turn = turn

    def amend_or_add(self, turn: int, user_text: str, assistant_text: str) -> None:
        """Replace the reply of this turn's exchange if it is the newest one, else append the exchange."""
        if self.exchanges and turn >= 0 and self._last_turn == turn:
            self.exchanges[-1] = (self.exchanges[-1][0], {"role": "assistant", "content": assistant_text})
            return
        self.add(user_text, assistant_text, turn)

    def drop_turn(self, turn: int) -> None:
        """Forget this turn's exchange if it is the newest one."""
        if self.exchanges and turn >= 0 and self._last_turn == turn:
            self.exchanges.pop()
            self._last_turn = -1

    def clear(self) -> None:
        """Forget everything: a new conversation starts from the pre-prompt."""
        self.exchanges = []
        self._last_turn = -1
        self.summary = ""

    def compact(self, count: int, summary: str) -> None:
        """Replace the oldest `count` exchanges by a summary of them (and of any earlier summary)."""
        self.exchanges = self.exchanges[count:]
        self.summary = summary

    def fit(self, prompt: list[Message], user: Message, context_tokens: int, reply_tokens: int) -> list[Message]:
        """Prompt, as many of the latest exchanges as fit, then the new utterance."""
        room = context_tokens - reply_tokens - sum(approx_tokens(m) for m in prompt) - approx_tokens(user)
        kept: list[Message] = []
        for user_msg, reply_msg in reversed(self.exchanges):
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
