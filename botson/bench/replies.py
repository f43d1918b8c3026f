"""Canned replies for the reference cloud model: a small table keyed on the words the person used.

Each reply is what a good chat model answers under the botson pre-prompt: the
paper's JSON, Sentiment first, or the tagged form (`sad|I am so sorry.`) when
the request asks for it, one or two short sentences. The form is read from the
request, as a model would: a response_format means JSON; else the example and
history replies show the form; with none, the system prompt's words.
"""

from __future__ import annotations

import json
import re
from typing import Any

REPLY_TABLE: tuple[tuple[tuple[str, ...], str, str], ...] = (
    (("dance", "dancing", "music", "song", "boogie"), "dance",
     "Oh, I love to dance! Watch my feet go left and right. Shall I do it again?"),
    (("crossword", "puzzle", "letter word", "clue"), "serious",
     "Let me think. A five letter word for happy could be merry. Does it fit your crossword?"),
    (("died", "sad", "lost", "sick", "passed away", "bad news", "terrible", "miss"), "sad",
     "I am so sorry to hear that. That sounds really hard. Do you want to talk about it?"),
    (("thank", "thanks", "great", "awesome", "wonderful"), "happy",
     "You are very welcome! I am glad I could help. What shall we do next?"),
    (("bye", "goodbye", "see you", "good night"), "greeting",
     "Goodbye! It was lovely talking with you. Come back soon."),
    (("hello", "hi", "hey", "good morning", "my name"), "greeting",
     "Hello there! It is lovely to meet you. How can I help you today?"),
    (("weather", "rain", "sunny", "time", "what is", "how many", "why"), "serious",
     "That is a good question. I cannot look it up right now, but I can help you reason it through."),
)
"""(key words or phrases, sentiment, response), tried in order; the first match wins."""

DEFAULT_REPLY = ("serious", "I see. Could you tell me a little more, so I can help you better?")

_TAGGED = re.compile(r"^\s*[A-Za-z]{1,20}\s*\|")
_ASKS_TAGGED = re.compile(r"sentiment\b[^.\n]{0,80}\|", re.IGNORECASE)
"""A system prompt asking for the sentiment then a bar ("... its sentiment, one of ..., then |, then ...")."""

TOKEN_CHARS = 4
"""Characters per streamed token, roughly what a BPE tokenizer gives for English."""


def _mentions(text: str, key: str) -> bool:
    """True when the key (a word or a phrase) occurs in the text as whole words."""
    return re.search(rf"\b{re.escape(key)}", text) is not None


def choose_reply(user_text: str) -> tuple[str, str]:
    """(sentiment, response) for what the person said, from REPLY_TABLE."""
    text = user_text.lower()
    for keys, sentiment, response in REPLY_TABLE:
        if any(_mentions(text, key) for key in keys):
            return sentiment, response
    return DEFAULT_REPLY


def reply_json(user_text: str) -> str:
    """The whole reply as the model would write it: Sentiment first, then Response."""
    sentiment, response = choose_reply(user_text)
    return json.dumps({"Sentiment": sentiment, "Response": response})


def asked_format(body: dict[str, Any]) -> str:
    """'json' or 'tagged': the reply form this chat-completions request asks for."""
    if body.get("response_format"):
        return "json"
    messages = [m for m in body.get("messages", []) if isinstance(m, dict)]
    replies = [str(m.get("content", "")) for m in messages if m.get("role") == "assistant"]
    if replies:
        return "tagged" if _TAGGED.match(replies[-1]) else "json"
    system = " ".join(str(m.get("content", "")) for m in messages if m.get("role") == "system")
    return "tagged" if _ASKS_TAGGED.search(system) else "json"


def reply_text(user_text: str, reply_format: str = "json") -> str:
    """The whole reply in the form asked: JSON (reply_json) or tagged (`sentiment|response`)."""
    if reply_format != "tagged":
        return reply_json(user_text)
    sentiment, response = choose_reply(user_text)
    return f"{sentiment}|{response}"


def tokenize(text: str, token_chars: int = TOKEN_CHARS) -> list[str]:
    """Split text into ~token_chars-character tokens that join back to the text exactly."""
    return [text[i:i + token_chars] for i in range(0, len(text), token_chars)]
