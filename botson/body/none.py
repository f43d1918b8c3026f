"""No body at all: the voice-only condition of a study. Accepts nothing, fails nothing."""

from __future__ import annotations


class NoBody:
    """A body that isn't there: play returns False without error, everything else does nothing."""

    name = "none"

    @property
    def available(self) -> bool:
        """Never: there is nothing to move."""
        return False

    async def start(self) -> None:
        """Nothing to connect."""

    async def play(self, gesture: str, seed: int | None = None, turn: int = 0) -> bool:
        """Refuse quietly: the conversation goes on voice-only."""
        return False

    async def look(self, neck_deg: float, ms: int = 100) -> bool:
        """No neck to turn."""
        return False

    async def wait_idle(self, timeout_s: float) -> bool:
        """Always idle."""
        return True

    async def rest(self) -> None:
        """Nothing to move."""

    async def close(self) -> None:
        """Nothing to disconnect."""
