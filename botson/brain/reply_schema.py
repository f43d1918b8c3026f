"""The reply's JSON schema and its size limits: the paper's field names, Sentiment first."""

from __future__ import annotations

import json
from typing import Any

from botson.brain.gesture_field import gesture_schema, gesture_tokens
from botson.brain.memory import REMEMBER_SCHEMA
from botson.profile import Profile

CHARS_PER_TOKEN_MAX = 8
"""A reply longer than this many characters per allowed token ignored max_tokens: it is cut there."""


def reply_schema(profile: Profile, remember: bool = False) -> dict[str, Any]:
    """JSON schema with the paper's field names, Sentiment first so the gesture can start early.

    With `remember` and a profile that names a memory field (remember_field), that field
    follows Response: facts the model noted, in the same inference."""
    properties: dict[str, Any] = {"Sentiment": {"type": "string", "enum": profile.sentiment_names}}
    properties.update(gesture_schema(profile))  # {} unless the profile lets the model choose the gesture
    properties["Response"] = {"type": "string"}
    if remember and profile.remember_field:
        properties[profile.remember_field] = REMEMBER_SCHEMA
    return {"type": "object", "properties": properties, "required": list(properties), "additionalProperties": False}


def reply_json(sentiment: str, response: str) -> str:
    """A reply as the model should write it: the paper's two fields, compact (no space after ',' or ':').

    The model copies the examples and its history: with SmolLM2's tokenizer the prefix before the
    first spoken word is 13 tokens spaced and 10 compact (docs/latency.md, "The output prefix")."""
    return compact_json({"Sentiment": sentiment, "Response": response})


def compact_json(value: Any) -> str:
    """JSON without the optional spaces (non-ASCII kept as is)."""
    return json.dumps(value, ensure_ascii=False, separators=(",", ":"))


def reply_tokens(profile: Profile) -> int:
    """Tokens a reply may use: room for about three budgets of words, so an overrun can be held."""
    return 40 + 3 * profile.word_budget + gesture_tokens(profile)


def reply_chars_max(profile: Profile) -> int:
    """Longest raw reply read from a model; an endless one (ignoring max_tokens) is cut here."""
    return CHARS_PER_TOKEN_MAX * reply_tokens(profile)
