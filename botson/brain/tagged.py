"""The tagged reply format: the sentiment's name, a bar, then the spoken text (`sad|Oh no, I'm sorry.`).

One inference as in the paper, the sentiment still first (the gesture leads the
voice), but 2 to 4 tokens before the first spoken word where the JSON prefix
`{"Sentiment":"sad","Response":"` takes 9 to 10 (docs/latency.md, "Session 8").
The history and the profile's example turns are kept as JSON and written in this
form only for the request (`as_tagged`); the final parse reads both forms.
The embedded model is held to it by a GBNF grammar (`tagged_grammar`).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

from botson.brain.base import Message

SEPARATOR = "|"
REPLY_FORMATS = ("auto", "json", "tagged")
"""brain.reply_format: 'auto' (tagged where it was measured to pay, docs/latency.md), or always one of the two."""
TAG_CHARS_MAX = 20
"""A tag is one word of at most this many letters; a reply whose start is anything else is not tagged."""
_TAG = re.compile(rf"\s*([A-Za-z]{{1,{TAG_CHARS_MAX}}})[ \t]*\|[ \t]*")
_MAYBE_TAG = re.compile(rf"\s*[A-Za-z]{{0,{TAG_CHARS_MAX}}}[ \t]*")
_LOOKS_TAGGED = re.compile(r"^\s*[A-Za-z]{1,20}\s*\|")


@dataclass(frozen=True)
class Tag:
    """A reply's tag: the word before the bar, and where the spoken text starts in the raw reply."""

    word: str
    text_start: int


def read_tag(raw: str) -> Tag | None:
    """The tag at the start of a reply, once its bar has arrived (None before, or when there is none)."""
    match = _TAG.match(raw)
    return Tag(match.group(1), match.end()) if match else None


def may_become_tag(raw: str) -> bool:
    """True while the reply's start is still only a word that a bar could follow (nothing is decided yet)."""
    return _MAYBE_TAG.fullmatch(raw) is not None


def looks_tagged(text: str) -> bool:
    """True when a message is written in the tagged form (a word, then a bar)."""
    return _LOOKS_TAGGED.match(text) is not None


def tagged_reply(sentiment: str, response: str) -> str:
    """A reply written in the tagged form."""
    return f"{sentiment}{SEPARATOR}{response}"


def as_tagged(content: str) -> str:
    """A stored JSON reply with exactly the two fields, in the tagged form; any other text as it is."""
    try:
        value = json.loads(content)
    except ValueError:
        return content
    if not isinstance(value, dict) or set(value) != {"Sentiment", "Response"}:
        return content
    return tagged_reply(str(value["Sentiment"]), str(value["Response"]).replace("\n", " "))


def format_line(sentiment_names: list[str]) -> str:
    """The system prompt's line that asks for the format (the examples show it too)."""
    names = ", ".join(sentiment_names)
    return (f"Begin every reply with its sentiment, one of {names}, then {SEPARATOR}, then what you say, "
            "as in the example turns.")


def tagged_messages(messages: list[Message], sentiment_names: list[str]) -> list[Message]:
    """A request's messages in the tagged form: the format line after the first system message, every
    assistant reply (examples and history) converted."""
    out: list[Message] = []
    for index, message in enumerate(messages):
        if message["role"] == "assistant":
            message = {**message, "content": as_tagged(message["content"])}
        elif index == 0 and message["role"] == "system":
            message = {**message, "content": f"{message['content']}\n{format_line(sentiment_names)}"}
        out.append(message)
    return out


def tagged_grammar(sentiment_names: list[str]) -> str:
    """GBNF for llama.cpp: one of the sentiments, the bar, then one line of text that starts with neither
    a space nor a brace (max_tokens ends a long one)."""
    choices = " | ".join(json.dumps(name) for name in sentiment_names)
    return f'root ::= ({choices}) "{SEPARATOR}" [^|{{}} \\n\\x00-\\x1f] [^|\\n\\x00-\\x1f]*\n'


def is_clean_tagged(raw: str, sentiment_names: list[str]) -> bool:
    """True when a raw reply is one line in the tagged form, its tag one of the sentiments, with words after it."""
    tag = read_tag(raw)
    if tag is None or tag.word not in sentiment_names:
        return False
    text = raw[tag.text_start:].strip()
    return bool(re.search(r"[A-Za-z]", text)) and "\n" not in text and SEPARATOR not in text
