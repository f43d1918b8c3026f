"""Find and read the JSON object in a model's reply, repairing what small models get wrong."""

from __future__ import annotations

import ast
import json
import re
from collections import deque
from collections.abc import Iterator
from typing import Any

_FENCE = re.compile(r"```[A-Za-z0-9_-]*\s*\n?(.*?)(?:```|$)", re.DOTALL)
_TRAILING_COMMA = re.compile(r",\s*([}\]])")
_BARE_KEY = re.compile(r"([{,]\s*)([A-Za-z_][A-Za-z0-9_ ]*?)\s*:")
_SMART_QUOTES = str.maketrans({"“": '"', "”": '"', "„": '"', "‘": "'", "’": "'"})


def strip_fences(text: str) -> tuple[str, bool]:
    """The inside of a ``` code fence, if the reply has one."""
    match = _FENCE.search(text)
    if not match or not match.group(1).strip():
        return text, False
    return match.group(1).strip(), True


def _brace_depths(text: str, start: int = 0) -> Iterator[tuple[int, int, str]]:
    """(index, brace depth after it, open quote) for each character, braces inside strings ignored."""
    depth, quote, i = 0, "", start
    while i < len(text):
        ch = text[i]
        if quote:
            if ch == "\\":
                i += 1
            elif ch == quote:
                quote = ""
        elif ch == '"':
            quote = ch
        elif ch in "{}":
            depth += 1 if ch == "{" else -1
        yield i, depth, quote
        i += 1


def object_span(text: str) -> tuple[int, int, bool] | None:
    """(start, end, closed) of the first {...} object, quotes respected; unclosed runs to the end."""
    start = text.find("{")
    if start < 0:
        return None
    for i, depth, quote in _brace_depths(text, start):
        if depth == 0 and not quote and text[i] == "}":
            return start, i + 1, True
    return start, len(text), False


def _close_truncated(text: str) -> str:
    """Close a string and braces a reply was cut off inside."""
    last = deque(_brace_depths(text), maxlen=1)
    _, depth, quote = last[0] if last else (0, 0, "")
    body = text.rstrip().rstrip("\\")
    if quote:
        body += quote
    body = body.rstrip().rstrip(",:")
    return body + "}" * max(depth, 0)


def _as_dict(value: Any) -> dict[str, Any] | None:
    """The value if it is a dict (JSON object), else None."""
    return value if isinstance(value, dict) else None


def _try_json(text: str) -> dict[str, Any] | None:
    """json.loads, or None."""
    try:
        return _as_dict(json.loads(text))
    except (ValueError, RecursionError):
        return None


def _try_python(text: str) -> dict[str, Any] | None:
    """A Python dict literal (single quotes, trailing commas), or None."""
    if len(text) > 4000:
        return None
    try:
        return _as_dict(ast.literal_eval(text))
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        return None


def loads_lenient(text: str, closed: bool = True) -> tuple[dict[str, Any] | None, list[str]]:
    """A JSON object from almost-JSON, with the repairs that made it readable."""
    text = text.translate(_SMART_QUOTES)
    found = _try_json(text)
    if found is not None:
        return found, []
    if not closed:
        found = _try_json(_close_truncated(text))
        if found is not None:
            return found, ["truncated json"]
    attempts: list[tuple[str, str]] = []
    no_commas = _TRAILING_COMMA.sub(r"\1", text)
    if no_commas != text:
        attempts.append(("trailing comma", no_commas))
    quoted = _BARE_KEY.sub(lambda m: f'{m.group(1)}"{m.group(2).strip()}":', no_commas)
    if quoted != no_commas:
        attempts.append(("unquoted keys", quoted))
    for repair, candidate in attempts:
        found = _try_json(candidate)
        if found is not None:
            return found, [repair]
    found = _try_python(text if closed else _close_truncated(text))
    if found is not None:
        return found, ["single quotes"]
    return None, []


def _string_value(text: str, start: int, stop_key: str | None) -> str:
    """A quoted or bare value starting at `start`, read leniently up to the next key or the end."""
    rest = text[start:]
    if rest[:1] in "\"'":
        quote = rest[0]
        body = rest[1:]
        if stop_key:  # unescaped inner quotes: read up to the quote before the next key
            nxt = re.search(rf"{quote}\s*[,;]?\s*[\"']?{stop_key}[\"']?\s*[:=]", body, re.IGNORECASE)
            if nxt:
                return body[: nxt.start()]
        end = re.search(rf"(?<!\\){quote}\s*(?:[,}}\n]|$)", body)
        return body[: end.start()] if end else body.rstrip("}\n ")
    bare = rest.split("\n", 1)[0]
    if stop_key:
        nxt = re.search(rf"[,;]?\s*[\"']?{stop_key}[\"']?\s*[:=]", bare, re.IGNORECASE)
        bare = bare[: nxt.start()] if nxt else bare
    return bare.rstrip(" ,}")


def fields_by_pattern(text: str, keys: tuple[str, ...]) -> dict[str, str]:
    """Key/value pairs found by pattern ('Response: ...', "'sentiment' = b") when nothing parses."""
    found: dict[str, str] = {}
    for key in keys:
        others = "|".join(k for k in keys if k != key)
        for match in re.finditer(rf"[\"']?\b{key}\b[\"']?\s*[:=]\s*", text, re.IGNORECASE):
            value = _string_value(text, match.end(), others or None)
            found[key] = value.replace('\\"', '"').replace("\\'", "'")
            break
    return found
