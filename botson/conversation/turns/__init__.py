"""Turn-taking strategies: how the robot hears a turn and when it may speak, over the same organs and events."""

from botson.conversation.turns.base import TurnTaking
from botson.conversation.turns.half_duplex import HalfDuplex

__all__ = ["HalfDuplex", "TurnTaking"]
