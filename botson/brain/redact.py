"""Keep API keys out of logs, events and error messages."""

from __future__ import annotations

import re

_SECRETS: set[str] = set()
_PATTERNS = [
    re.compile(r"\bsk-[A-Za-z0-9_\-]{8,}"),
    re.compile(r"(?i)(bearer\s+)[A-Za-z0-9._\-]{8,}"),
    re.compile(r"(?i)((?:api[-_]?key|access[-_]?token)[\"']?\s*[:=]\s*[\"']?)[A-Za-z0-9._\-]{8,}"),
]
MASK = "***"


def register_secret(value: str | None) -> None:
    """Remember a key so that redact() removes it wherever it shows up."""
    if value and len(value) >= 4:
        _SECRETS.add(value)


def redact(text: str) -> str:
    """The text with every registered key and anything that looks like one masked."""
    for secret in sorted(_SECRETS, key=len, reverse=True):
        text = text.replace(secret, MASK)
    for pattern in _PATTERNS:
        text = pattern.sub(lambda m: (m.group(1) if m.groups() else "") + MASK, text)
    return text
