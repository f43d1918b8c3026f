"""The messages a conversation starts from: the profile's pre-prompt, and its example turns if any.

A profile may end its pre-prompt with an `Example turns:` section of
`User: ...` / `Botson: ...` lines. Those become prior user/assistant messages
(few-shot), which small models follow far better than a description of the
format. The `paper` profile has none, so it is sent word for word. JSON example replies are
sent compact (no optional spaces), as the history is: 3 tokens fewer before the first spoken word.
"""

from __future__ import annotations

import json
import re

from botson.brain.base import Message
from botson.brain.reply_schema import compact_json

EXAMPLES_MARKER = "Example turns:"
_LINE = re.compile(r"^\s*(User|Botson)\s*:\s*(.+?)\s*$")


def split_preprompt(preprompt: str) -> tuple[str, list[tuple[str, str]]]:
    """(system text, [(user, assistant), ...]) from a pre-prompt with an optional examples section."""
    head, marker, tail = preprompt.partition(EXAMPLES_MARKER)
    if not marker:
        return preprompt, []
    pairs: list[tuple[str, str]] = []
    user: str | None = None
    for line in tail.splitlines():
        match = _LINE.match(line)
        if not match:
            continue
        role, text = match.groups()
        if role == "User":
            user = text
        elif user is not None:
            pairs.append((user, text))
            user = None
    return head.strip(), pairs


def prompt_messages(preprompt: str) -> list[Message]:
    """System message then example exchanges: the fixed start of every conversation."""
    system, pairs = split_preprompt(preprompt)
    messages: list[Message] = [{"role": "system", "content": system}]
    for user, assistant in pairs:
        messages += [{"role": "user", "content": user}, {"role": "assistant", "content": compact_reply(assistant)}]
    return messages


def compact_reply(text: str) -> str:
    """An example reply that is a JSON object, written compact (the model copies it: fewer tokens before
    the first spoken word); any other text as it is."""
    try:
        value = json.loads(text)
    except ValueError:
        return text
    return compact_json(value) if isinstance(value, dict) else text
