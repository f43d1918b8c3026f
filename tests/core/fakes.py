"""A stand-in for a cloud LLM (which this machine can't reach): a backend with verbs."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import Any

from botson.brain.base import BackendError, Message


class ScriptedBackend:
    """Streams prepared replies in small pieces; records what it was asked."""

    def __init__(self, replies: list[str] | None = None, fail: str = "", chunk_chars: int = 4,
                 delay_s: float = 0.002) -> None:
        self.name = "scripted"
        self.context_tokens = 4096
        self.replies = list(replies or [])
        self.fail = fail
        self.chunk_chars = chunk_chars
        self.delay_s = delay_s
        self.requests: list[list[Message]] = []

    def will_reply(self, raw: str) -> None:
        """Queue the raw text of the next reply."""
        self.replies.append(raw)

    async def stream(self, messages: list[Message], schema: dict[str, Any] | None,
                     max_tokens: int) -> AsyncIterator[str]:
        """The next prepared reply, a few characters at a time."""
        self.requests.append(messages)
        if self.fail:
            raise BackendError(self.fail)
        raw = self.replies.pop(0) if self.replies else ""
        for start in range(0, len(raw), self.chunk_chars):
            await asyncio.sleep(self.delay_s)
            yield raw[start:start + self.chunk_chars]

    def close(self) -> None:
        """Nothing to free."""
