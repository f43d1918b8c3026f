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


MAX_CHUNK_CHARS = 250
"""Longest piece handed to a synthesizer at once: keeps latency and memory bounded on a 10,000-character reply."""
_CLAUSE_BREAK = re.compile(r"(?<=[,;:])\s+")


def _split_long(sentence: str, max_chars: int) -> list[str]:
    """Break an over-long sentence at clause marks, then at spaces, then anywhere."""
    pieces: list[str] = []
    current = ""
    for part in _CLAUSE_BREAK.split(sentence):
        for word in part.split(" "):
            while len(word) > max_chars:
                if current:
                    pieces.append(current)
                    current = ""
                pieces.append(word[:max_chars])
                word = word[max_chars:]
            joined = f"{current} {word}".strip()
            if len(joined) > max_chars:
                pieces.append(current)
                current = word
            else:
                current = joined
        if current and len(current) > max_chars // 2:
            pieces.append(current)
            current = ""
    if current:
        pieces.append(current)
    return [p for p in pieces if p]


def speakable_chunks(text: str, max_chars: int = MAX_CHUNK_CHARS) -> list[str]:
    """Cleaned sentences of at most max_chars each, in order; [] when nothing is speakable."""
    from botson.brain.sentences import split_sentences

    chunks: list[str] = []
    for sentence in split_sentences(text or ""):
        cleaned = clean_text(sentence)
        if cleaned:
            chunks.extend(_split_long(cleaned, max_chars) if len(cleaned) > max_chars else [cleaned])
    return chunks
