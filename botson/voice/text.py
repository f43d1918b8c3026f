"""Clean a reply before speaking it: no markup, emoji or scripts the voice can't say; never crash."""

from __future__ import annotations

import re
import unicodedata

_MARKDOWN_LINK = re.compile(r"\[([^\]]*)\]\([^)]*\)")
_HTML_TAG = re.compile(r"<[^>]{0,200}>")
_URL = re.compile(r"https?://\S+")
_MARKUP_CHARS = re.compile(r"[*_`#~|<>\[\]{}\\^]+")
_SPACES = re.compile(r"\s+")
_KEEP_CATEGORIES = ("Ll", "Lu", "Lt", "Nd", "Zs", "Pd", "Po", "Ps", "Pe", "Pi", "Pf")


def _speakable(char: str) -> bool:
    """Latin letters, digits, spaces and punctuation; not emoji, symbols or other scripts."""
    if char.isascii():
        return char.isprintable()
    if unicodedata.category(char) not in _KEEP_CATEGORIES:
        return False
    if unicodedata.category(char).startswith("L"):
        return "LATIN" in unicodedata.name(char, "")
    return True


def clean_text(text: str) -> str:
    """Speakable text: markup stripped, emoji and non-Latin scripts dropped, whitespace collapsed ('' if none left)."""
    text = unicodedata.normalize("NFC", text or "")
    text = _MARKDOWN_LINK.sub(r"\1", text)
    text = _URL.sub(" link ", _HTML_TAG.sub(" ", text))
    text = _MARKUP_CHARS.sub(" ", text)
    text = "".join(ch if _speakable(ch) else " " for ch in text)
    text = _SPACES.sub(" ", text).strip()
    return text if any(ch.isalnum() for ch in text) else ""
