"""What every turn-taking strategy does for the robot: hear one spoken turn and answer it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from botson.conversation.result import TurnResult


class TurnTaking(Protocol):
    """One way of taking turns (the paper's half-duplex, full-duplex with barge-in, a realtime server)."""

    name: str
    speculative: bool
    """True when the reply may start on the pause transcript, before the end of the turn is confirmed."""

    @property
    def mutes_mic(self) -> bool:
        """True when the mic is muted while the robot speaks (it cannot be interrupted)."""
        ...

    async def hear_and_reply(self, no_speech_ms: int | None = None) -> TurnResult | None:
        """Listen for one utterance and answer it; None when nobody spoke (within no_speech_ms, silently, if given)."""
        ...

    async def close(self) -> None:
        """Stop whatever the strategy runs in the background."""
        ...
