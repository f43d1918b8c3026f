"""Turn whatever a model returned into a speakable reply and a valid sentiment.

Minimal first version: JSON, then a field regex, then plain text. The brain
issue deepens it; the contract (parse_reply -> ParsedReply) stays.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

from botson.profile import Profile

EMPTY_REPLY_TEXT = "Sorry, I didn't catch that. Could you say it again?"


@dataclass(frozen=True)
class ParsedReply:
    """A reply that is always safe to speak and gesture."""

    response: str
    sentiment: str
    repaired: list[str] = field(default_factory=list)
    """What had to be fixed, e.g. ['no json', 'sentiment fallback']."""


_FIELD = r'["\']?{name}["\']?\s*:\s*["\']((?:[^"\\]|\\.)*)["\']'


def _field(raw: str, name: str) -> str | None:
    """A string field's value found by pattern, any key case."""
    match = re.search(_FIELD.format(name=name), raw, re.IGNORECASE)
    return match.group(1) if match else None


def _sentiment_name(value: str, profile: Profile) -> str | None:
    """A sentiment name from 'b', 'happy', 'B)' or 'b (happy)'."""
    for token in re.findall(r"[a-zA-Z]+", value):
        found = profile.sentiment(token)
        if found:
            return found.name
    return None


def parse_reply(raw: str, profile: Profile) -> ParsedReply:
    """Parse a raw model reply; never raises."""
    repaired: list[str] = []
    text = raw.strip()
    response: str | None = None
    sentiment_value: str | None = None
    try:
        data = json.loads(text)
        if isinstance(data, dict):
            lowered = {str(k).lower(): v for k, v in data.items()}
            response = str(lowered.get("response", "")) or None
            sentiment_value = str(lowered.get("sentiment", "")) or None
    except (json.JSONDecodeError, ValueError):
        response, sentiment_value = _field(text, "response"), _field(text, "sentiment")
        repaired.append("not valid json" if response is not None else "no json")
    if response is None:
        response = text
    sentiment = _sentiment_name(sentiment_value or "", profile)
    if sentiment is None:
        sentiment = profile.fallback_sentiment
        repaired.append("sentiment fallback")
    response = response.strip()
    if not response:
        response = EMPTY_REPLY_TEXT
        repaired.append("empty reply")
    return ParsedReply(response, sentiment, repaired)
