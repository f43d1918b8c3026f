"""Line numbers for TOML keys: tomllib gives none, so scan the text for tables and keys.

Paths look like ("conditions", 1, "profile") or ("survey", "items", 3): tables and
keys by name, arrays of tables ([[x]]) by index from 0.
"""

from __future__ import annotations

import re

Path = tuple[str | int, ...]

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-\"' ]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+)\s*=")


class LineIndex:
    """Maps the paths of a TOML text's tables and keys to their 1-based line numbers."""

    def __init__(self, text: str) -> None:
        self._lines: dict[Path, int] = {}
        self._scan(text)

    def _scan(self, text: str) -> None:
        """Walk the text once, tracking the current table and skipping multi-line strings."""
        counts: dict[tuple[str, ...], int] = {}
        table: Path = ()
        in_string = ""
        for number, line in enumerate(text.splitlines(), start=1):
            if in_string:
                if line.count(in_string) % 2 == 1:
                    in_string = ""
                continue
            header = _HEADER.match(line)
            if header:
                table = self._enter(header.group(1), header.group(2), counts)
                self._lines.setdefault(table, number)
                continue
            key = _KEY.match(line)
            if key:
                self._lines.setdefault((*table, key.group(1)), number)
            in_string = _opens_multiline(line)

    @staticmethod
    def _enter(brackets: str, dotted: str, counts: dict[tuple[str, ...], int]) -> Path:
        """The path of a [table] or the next element of an [[array]]."""
        names = tuple(part.strip().strip("\"'") for part in dotted.split("."))
        if brackets == "[":
            return names
        index = counts.get(names, -1) + 1
        counts[names] = index
        return (*names, index)

    def line(self, path: Path) -> int:
        """The line of a path, or of its nearest enclosing table that is found; 0 if none."""
        for length in range(len(path), 0, -1):
            found = self._lines.get(path[:length])
            if found:
                return found
        return 0


def _opens_multiline(line: str) -> str:
    """The triple quote a line leaves open ('' if none)."""
    for quote in ('"""', "'''"):
        if line.count(quote) % 2 == 1:
            return quote
    return ""
