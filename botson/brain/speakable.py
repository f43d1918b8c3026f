"""Make reply text safe to speak: no markup, emoji, stray JSON punctuation or role prefixes."""

from __future__ import annotations

import re
import unicodedata

_MARKUP = [
    (re.compile(r"<[^>]{1,80}>"), " "),  # html tags
    (re.compile(r"!?\[([^\]]*)\]\([^)]*\)"), r"\1"),  # markdown links
    (re.compile(r"https?://\S+"), " "),
    (re.compile(r"(\*\*|__|\*|`+|~~)"), ""),
    (re.compile(r"^\s*(#+|[-*•]|\d+[.)])\s+", re.MULTILINE), ""),  # headings, bullets
    (re.compile(r"\\[nrt]"), " "),  # escaped newlines left in text
    (re.compile(r"[{}\[\]|<>\\^_=#*`~]"), " "),
]
_ROLE = re.compile(r"^\s*(botson|assistant|robot|bot|ai|response|answer|reply)\s*:\s*", re.IGNORECASE)
_SPACES = re.compile(r"\s+")
_SPACE_BEFORE_PUNCT = re.compile(r"\s+([,.!?;:])")


def _is_symbol(ch: str) -> bool:
    """Emoji, pictographs, control characters and private-use code points."""
    category = unicodedata.category(ch)
    return category in ("So", "Sk", "Cc", "Cf", "Co", "Cs", "Cn") and ch not in "\n\t"


def speakable(text: str) -> tuple[str, bool]:
    """(text the voice can read aloud, whether anything was removed)."""
    out = "".join(" " if _is_symbol(ch) else ch for ch in text)
    for pattern, replacement in _MARKUP:
        out = pattern.sub(replacement, out)
    out = _ROLE.sub("", out)
    out = _SPACE_BEFORE_PUNCT.sub(r"\1", _SPACES.sub(" ", out)).strip(" \"',:;")
    return out, _SPACES.sub(" ", out) != _SPACES.sub(" ", text).strip()


def has_words(text: str) -> bool:
    """True when the text has at least one letter or digit to say."""
    return any(ch.isalnum() for ch in text)


PLACEHOLDERS = ("x", "y", "...", "response", "text", "your response", "reply")
"""Template words a small model copies from the prompt instead of answering ('x' in the paper's)."""


def is_placeholder(text: str) -> bool:
    """True for a reply that is only a template placeholder, like the paper's 'x'."""
    return text.strip(" .\"'").lower() in PLACEHOLDERS
