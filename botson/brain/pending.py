"""A reply streamed without touching the brain until it is committed (the speculative reply)."""

from __future__ import annotations

import contextlib
from collections.abc import AsyncGenerator
from typing import TYPE_CHECKING

from botson.brain.reply_state import ReplyState
from botson.events import Event

if TYPE_CHECKING:
    from botson.brain.brain import Brain


class PendingReply:
    """A reply streamed without touching the brain: commit() makes its changes, abort() stops it.

    Used for the speculative reply during the end silence: the stream may be
    committed before or after it has ended; the changes are made once both
    have happened. A reply never committed leaves the history and held text as they were.
    """

    def __init__(self, brain: Brain, text: str, turn: int) -> None:
        self.brain, self.text, self.turn = brain, text, turn
        self._reply = ReplyState(brain.new_budget(), turn=turn)
        self._ended = False
        self._committed = False
        self._applied = False
        self.events: AsyncGenerator[Event, None] = self._stream()
        """The reply's events (as Brain.respond yields them)."""

    async def _stream(self) -> AsyncGenerator[Event, None]:
        """The brain's events; the changes are made at the end if the reply was committed."""
        async for event in self.brain._respond(self.text, self.turn, self._reply):
            yield event
        self._ended = True
        self._apply_if_ready()

    def commit(self) -> None:
        """Use this reply: its exchange and held text go into the brain once its stream has ended."""
        self._committed = True
        self._apply_if_ready()

    async def abort(self) -> None:
        """Throw the reply away: close its stream (which closes the backend's) and change nothing."""
        self._committed = False
        with contextlib.suppress(Exception):
            await self.events.aclose()

    def _apply_if_ready(self) -> None:
        """Make the changes once, when the reply is both committed and complete."""
        if self._committed and self._ended and not self._applied:
            self._applied = True
            self.brain._apply(self._reply)
