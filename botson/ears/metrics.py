"""Hearing metrics: word error rate and percentiles."""

from __future__ import annotations

import re

import numpy as np

_WORD = re.compile(r"[a-z0-9']+")


def words(text: str) -> list[str]:
    """Lower-case words without punctuation (the normalisation WER is computed on)."""
    return _WORD.findall(text.lower().replace("-", " "))


def word_errors(reference: str, hypothesis: str) -> int:
    """Substitutions + deletions + insertions between two texts (word-level Levenshtein)."""
    ref, hyp = words(reference), words(hypothesis)
    row = list(range(len(hyp) + 1))
    for i, ref_word in enumerate(ref, 1):
        previous, row[0] = row[0], i
        for j, hyp_word in enumerate(hyp, 1):
            previous, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, previous + (ref_word != hyp_word))
    return row[-1]


def wer(pairs: list[tuple[str, str]]) -> float:
    """Corpus word error rate: total errors over total reference words."""
    total = sum(len(words(ref)) for ref, _ in pairs)
    return sum(word_errors(ref, hyp) for ref, hyp in pairs) / total if total else 0.0


def percentile(values: list[float], q: float) -> float | None:
    """The q-th percentile (None for no values)."""
    return float(np.percentile(values, q)) if values else None
