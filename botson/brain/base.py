"""What the brain promises: a chat backend streams tokens; the Brain turns them into reply events."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Any, Protocol

Message = dict[str, str]
"""One chat message: {'role': 'system'|'user'|'assistant', 'content': ...}."""


class BackendError(Exception):
    """A backend failed; `transient` says whether retrying may help. The message never holds a key."""

    def __init__(self, message: str, transient: bool = False, retry_after_s: float | None = None) -> None:
        super().__init__(message)
        self.transient = transient
        self.retry_after_s = retry_after_s
        """Wait the server asked for (429 Retry-After), seconds."""


class ChatBackend(Protocol):
    """An LLM that streams a chat completion.

    A backend may also say why its latest stream ended in `finish_reason` ('length': max_tokens cut the reply;
    the brain reads it with getattr, so a tagged reply's unfinished last sentence is not spoken)."""

    name: str
    """Shown in events and logs, e.g. 'embedded:SmolLM2-135M' or 'openai:gpt-4o'."""
    context_tokens: int
    """The model's context window, tokens."""

    def stream(
        self, messages: list[Message], schema: dict[str, Any] | None, max_tokens: int
    ) -> AsyncIterator[str]:
        """Text deltas of the reply as they come; raises BackendError on failure."""
        ...

    def close(self) -> None:
        """Free the model or the connection."""
        ...


class GrammarBackend(ChatBackend, Protocol):
    """A backend whose stream also takes a GBNF grammar (llama.cpp); it says so with accepts_grammar = True."""

    accepts_grammar: bool

    def stream(
        self, messages: list[Message], schema: dict[str, Any] | None, max_tokens: int, grammar: str = ""
    ) -> AsyncIterator[str]:
        """Text deltas of the reply, held to the grammar when one is given."""
        ...
