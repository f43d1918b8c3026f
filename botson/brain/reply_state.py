"""What one reply has done so far, and the text an over-long reply held for the next turn."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from botson.brain.budget import WordBudget


@dataclass
class HeldText:
    """Text kept from an over-long reply, and its sentiment."""

    text: str
    sentiment: str


@dataclass
class ReplyState:
    """What one respond() call has already sent out."""

    budget: WordBudget
    sentiment: str | None = None
    first_token: bool = False
    errors: list[str] = field(default_factory=list)
    exchange: tuple[str, str] | None = None
    """(user text, assistant JSON) for the history, once the reply is closed."""
    held_next: HeldText | None = None
    """Text the budget held back, offered in the next turn."""
    turn: int = 0
    """The turn this reply answers (an interrupted reply amends its own exchange)."""
    notes: list[str] = field(default_factory=list)
    """What was cut or dropped on the way (for ReplyDone.repaired)."""
    foreign: int = 0
    """Sentences dropped because the voice can't read their script."""
    asked_again: bool = False
    """The person said these words before in this conversation (the same answer may be said again)."""
    heard: str = ""
    """The person's words this reply answers (memory takes their facts when the reply is used)."""
    offer: str = ""
    """The offer to go on said after the spoken part ('' when nothing is held)."""
    noted: Any = None
    """The model's memory field (raw), taken into memory with the reply."""

    @property
    def started(self) -> bool:
        """True once a sentence went to the voice: the reply can't start over."""
        return bool(self.budget.spoken)
