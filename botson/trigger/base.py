"""What starts a conversation: a button press, the Enter key, the web page."""

from __future__ import annotations

from typing import Protocol


class Trigger(Protocol):
    """Waits for the person to say 'I want to talk'."""

    name: str

    async def wait(self) -> bool:
        """Block until pressed; False when the trigger is closed (quit)."""
        ...

    def close(self) -> None:
        """Release the button or the keyboard."""
        ...
