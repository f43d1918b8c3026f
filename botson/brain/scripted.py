"""A backend that replies from a script: deterministic replies for tests and demos, no model needed."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import Any

from botson.brain.base import BackendError, Message


class ScriptedBackend:
    """Streams the replies it was told to say, in order, a few characters at a time."""

    def __init__(self, name: str = "scripted", context_tokens: int = 2048, chunk_chars: int = 4,
                 accepts_grammar: bool = False) -> None:
        self.name = name
        self.accepts_grammar = accepts_grammar
        """Take a GBNF grammar as llama.cpp does (recorded, not enforced: the script is said as written)."""
        self.context_tokens = context_tokens
        self.chunk_chars = chunk_chars
        self.requests: list[list[Message]] = []
        """The messages of every request, for tests to inspect."""
        self.schemas: list[dict[str, Any] | None] = []
        """The reply schema of every request."""
        self.grammars: list[str] = []
        """The grammar of every request ('' for none)."""
        self.finish_reason = ""
        """Why the latest reply ended: its scripted finish_reason once it was all streamed ('' before)."""
        self._script: list[tuple[str, BackendError | None, float, str]] = []

    def say(self, raw: str, delay_s: float = 0.0, finish_reason: str = "stop") -> ScriptedBackend:
        """Queue a raw reply (streamed in chunks, delay_s between them); finish_reason 'length' says max_tokens
        cut it, as a model's server would."""
        self._script.append((raw, None, delay_s, finish_reason))
        return self

    def fail(self, message: str = "scripted failure", after: str = "", transient: bool = False) -> ScriptedBackend:
        """Queue a failure, after streaming `after` first."""
        self._script.append((after, BackendError(message, transient=transient), 0.0, ""))
        return self

    async def stream(self, messages: list[Message], schema: dict[str, Any] | None,
                     max_tokens: int, grammar: str = "") -> AsyncIterator[str]:
        """The next scripted reply, chunk by chunk."""
        self.requests.append(list(messages))
        self.schemas.append(schema)
        self.grammars.append(grammar)
        if not self._script:
            raise BackendError(f"{self.name}: nothing left to say")
        self.finish_reason = ""
        raw, error, delay_s, finish_reason = self._script.pop(0)
        for start in range(0, len(raw), self.chunk_chars):
            if delay_s:
                await asyncio.sleep(delay_s)
            yield raw[start:start + self.chunk_chars]
        if error:
            raise error
        self.finish_reason = finish_reason

    def close(self) -> None:
        """Nothing to free."""
