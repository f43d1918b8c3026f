"""Turn whatever a model returned into a speakable reply and a valid sentiment, noting each repair.

Order of attempts: strip code fences; a tagged reply (`sad|Oh no.`, tagged.py) is read by its tag; find the first {...} object and read it as
JSON, repairing trailing commas, bare keys, single quotes or a cut-off end; else
read `Response: ...` / `Sentiment: ...` fields by pattern; else take the text as
the reply. The sentiment may be a name, a letter, 'B)', 'b (happy)', a synonym, or
the paper's letter glued to the end of the text; when none is found the profile's
fallback is used. The text is cleaned of markup and emoji so the voice can say it.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any

from botson.brain.lenient import fields_by_pattern, loads_lenient, object_span, strip_fences
from botson.brain.sentiment import glued_letter, read_sentiment
from botson.brain.speakable import has_words, is_placeholder, speakable
from botson.brain.tagged import is_clean_tagged, read_tag
from botson.profile import Profile

EMPTY_REPLY_TEXT = "Sorry, I didn't catch that. Could you say it again?"
MAX_RAW_CHARS = 20000
"""Longer replies are cut before parsing: nothing a robot says in one turn is that long."""
RESPONSE_KEYS = ("response", "text", "reply", "answer", "message", "content", "speech", "say")
SENTIMENT_KEYS = ("sentiment", "emotion", "mood", "feeling", "label", "gesture", "sentimentletter")
_SENTIMENT_LABEL = re.compile(r"[(\[]?\s*[\"']?\bsentiment\b[\"']?\s*[:=][^\n]*", re.IGNORECASE)


@dataclass(frozen=True)
class ParsedReply:
    """A reply that is always safe to speak and gesture."""

    response: str
    sentiment: str
    repaired: list[str] = field(default_factory=list)
    """What had to be fixed, e.g. ['code fence', 'sentiment fallback']; empty for a clean reply."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, as `botson brain parse` prints it."""
        return {"response": self.response, "sentiment": self.sentiment, "repaired": list(self.repaired)}


def _key(name: object) -> str:
    """A dict key reduced to lower-case letters, so 'RESPONSE', 'response ' and 'Sentiment_' match."""
    return re.sub(r"[^a-z]", "", str(name).lower())


def _pick(data: dict[str, Any], keys: tuple[str, ...], repaired: list[str]) -> Any:
    """The first value whose key is one of `keys` (any case); notes a key that needed matching."""
    by_key = {_key(k): (k, v) for k, v in data.items()}
    for wanted in keys:
        if wanted in by_key:
            original, value = by_key[wanted]
            if original not in ("Response", "Sentiment") and "key case" not in repaired:
                repaired.append("key case")
            return value
    return None


def _as_text(value: Any) -> str | None:
    """A response value as text: lists are joined, objects and numbers stringified."""
    if value is None:
        return None
    if isinstance(value, list):
        return " ".join(t for t in (_as_text(v) for v in value) if t)
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


def _read_object(text: str, repaired: list[str]) -> tuple[dict[str, Any] | None, str]:
    """The reply's JSON object if one can be read, and the prose outside it."""
    span = object_span(text)
    if span is None:
        return None, text
    start, end, closed = span
    data, repairs = loads_lenient(text[start:end], closed)
    if data is None:
        return None, text
    repaired.extend(repairs)
    outside = (text[:start] + " " + text[end:]).strip()
    if outside:
        repaired.append("prose around json")
    return data, outside


def _nested(response: str, repaired: list[str]) -> tuple[str, Any]:
    """Unwrap a reply whose Response string is itself a JSON reply."""
    if "{" not in response:
        return response, None
    inner, _ = _read_object(response, [])
    if inner is None:
        return response, None
    inner_response = _as_text(_pick(inner, RESPONSE_KEYS, []))
    if inner_response is None:
        return response, None
    repaired.append("nested json")
    return inner_response, _pick(inner, SENTIMENT_KEYS, [])


def _fields(text: str, repaired: list[str]) -> tuple[str | None, Any, str]:
    """Response and sentiment of the reply: from its tag, its JSON, key patterns, or the text itself."""
    tag = read_tag(text)
    if tag is not None:  # JSON after the tag is unwrapped by _nested
        return text[tag.text_start:].replace("\n", " ").replace("|", " "), tag.word, ""
    data, outside = _read_object(text, repaired)
    if data is not None:
        response = _as_text(_pick(data, RESPONSE_KEYS, repaired))
        sentiment = _pick(data, SENTIMENT_KEYS, repaired)
        if response is None and outside:
            response = outside
        if sentiment is None and outside:
            sentiment = fields_by_pattern(outside, ("sentiment",)).get("sentiment")
        return response, sentiment, outside
    found = fields_by_pattern(text, ("response", "sentiment"))
    if "response" in found:
        repaired.append("fields by pattern")
        return found["response"], found.get("sentiment"), ""
    repaired.append("no json")
    return _SENTIMENT_LABEL.sub(" ", text), found.get("sentiment"), ""


def _sentiment(value: Any, response: str, profile: Profile, repaired: list[str]) -> tuple[str, str]:
    """(sentiment name, response without a glued letter), the fallback when nothing says which."""
    name, interpreted = read_sentiment(value, profile) if value is not None else (None, False)
    if interpreted:
        repaired.append("sentiment interpreted")
    trimmed, glued = glued_letter(response, profile)
    if glued:
        repaired.append("letter removed from text")
        response = trimmed
        if name is None:
            name = glued
            repaired.append("sentiment from end of text")
    if name is None:
        repaired.append("sentiment fallback")
        name = profile.fallback_sentiment
    return name, response


def _parse(raw: str, profile: Profile) -> ParsedReply:
    """The parse itself (may raise on pathological input; parse_reply guards it)."""
    repaired: list[str] = []
    text = (raw or "")[:MAX_RAW_CHARS].strip()
    text, fenced = strip_fences(text)
    if fenced:
        repaired.append("code fence")
    response, sentiment_value, _ = _fields(text, repaired) if text else (None, None, "")
    response, inner_sentiment = _nested(response or "", repaired)
    if sentiment_value is None:
        sentiment_value = inner_sentiment
    sentiment, response = _sentiment(sentiment_value, response, profile, repaired)
    response, cleaned = speakable(response)
    if cleaned:
        repaired.append("markup removed")
    if is_placeholder(response):
        repaired.append("placeholder reply")
        response = ""
    if not has_words(response):
        repaired.append("empty reply")
        response = EMPTY_REPLY_TEXT
    return ParsedReply(response, sentiment, repaired)


def parse_reply(raw: str, profile: Profile) -> ParsedReply:
    """Parse a raw model reply into a speakable reply and a valid sentiment; never raises."""
    try:
        return _parse(raw, profile)
    except Exception as exc:  # noqa: BLE001 - a model's reply must never break a turn
        return ParsedReply(EMPTY_REPLY_TEXT, profile.fallback_sentiment, [f"parser failed: {type(exc).__name__}"])


def is_clean_reply(raw: str, profile: Profile, reply_format: str = "json") -> bool:
    """True when the raw reply is clean in the format asked: one JSON object with both fields, or one tagged
    line whose tag is one of the profile's sentiments."""
    if reply_format == "tagged":
        return is_clean_tagged(raw, profile.sentiment_names)
    return is_clean_json(raw)


def is_clean_json(raw: str) -> bool:
    """True when the raw reply is one JSON object with a Response and a Sentiment field, as asked."""
    try:
        data = json.loads(raw.strip())
    except (ValueError, RecursionError):
        return False
    return isinstance(data, dict) and {"response", "sentiment"} <= {_key(k) for k in data}
