"""Which sampling parameters a chat model takes: classic models (GPT-4o) or reasoning models (GPT-5, o-series).

Reasoning models refuse `temperature` and `max_tokens`; they take
`max_completion_tokens` and `reasoning_effort`. The family is guessed from the
model name (an Azure deployment may be named anything), and a server that
refuses a parameter teaches the backend once: ModelParams.learn() switches the
family, or raises the effort to the next one the model accepts, and the same
turn is asked again.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Literal

Family = Literal["classic", "reasoning"]
EFFORTS = ("none", "minimal", "low", "medium", "high")
"""Reasoning efforts, fastest first."""
_REASONING_NAME = re.compile(r"^(o\d|gpt-5)")
_NO_NONE_EFFORT = re.compile(r"^gpt-5(-mini|-nano|-pro)?(-\d{4}-\d{2}-\d{2})?$")
"""GPT-5 itself takes 'minimal' at the lowest; GPT-5.1 and later take 'none'."""


def model_family(model: str) -> Family:
    """'reasoning' for GPT-5-family and o-series names (not their -chat variants), else 'classic'."""
    name = model.lower().rsplit("/", 1)[-1]
    return "reasoning" if _REASONING_NAME.match(name) and "-chat" not in name else "classic"


def lowest_effort(model: str) -> str:
    """The fastest reasoning effort this model is known to accept."""
    name = model.lower().rsplit("/", 1)[-1]
    if name.startswith("o"):
        return "low"
    return "minimal" if _NO_NONE_EFFORT.match(name) else "none"


@dataclass
class ModelParams:
    """The parameters one backend sends, and what the server has taught it."""

    model: str
    temperature: float
    effort: str = ""
    """brain.reasoning_effort; empty: the lowest the model accepts."""
    family: Family = "classic"

    def __post_init__(self) -> None:
        self.family = model_family(self.model)
        if not self.effort:
            self.effort = lowest_effort(self.model)
        self._learned: set[str] = set()

    def request(self, max_tokens: int) -> dict[str, Any]:
        """The sampling part of a chat.completions request for this family."""
        if self.family == "reasoning":
            return {"max_completion_tokens": max_tokens, "reasoning_effort": self.effort}
        return {"max_tokens": max_tokens, "temperature": self.temperature}

    def learn(self, error_text: str) -> bool:
        """Adapt to a 400 that refuses one of our parameters; True when the request is worth sending again."""
        text = error_text.lower()
        if "reasoning_effort" in text or "reasoning.effort" in text:
            return self._raise_effort(text)
        refused_classic = "max_tokens" in text.replace("max_completion_tokens", "") or "temperature" in text
        if self.family == "classic" and refused_classic:
            return self._switch("reasoning")
        if self.family == "reasoning" and "max_completion_tokens" in text:
            return self._switch("classic")
        return False

    def _switch(self, family: Family) -> bool:
        """Change family once (a second refusal of the same kind is a real error)."""
        if family in self._learned:
            return False
        self._learned.add(family)
        self.family = family
        return True

    def _raise_effort(self, text: str) -> bool:
        """A refused reasoning_effort value: the next one up; the parameter itself refused: a classic model."""
        if self.family == "classic":
            return False
        if "does not support '" not in text:
            return self._switch("classic")
        later = EFFORTS[EFFORTS.index(self.effort) + 1:] if self.effort in EFFORTS else ()
        if not later:
            return False
        listed = [e for e in later if f"'{e}'" in text]
        self.effort = (listed or list(later))[0]
        return True
