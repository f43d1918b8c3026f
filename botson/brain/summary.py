"""When the dialogue outgrows the context window, its oldest turns are summarised, not dropped.

The same model writes the summary between turns (after a reply is used, while
the person speaks), so no reply waits for it; a new reply that starts first
cancels it (it is tried again after that reply). The summary then rides in the
late system note with the memory.
"""

from __future__ import annotations

import asyncio
import contextlib
import json

from botson.brain.base import ChatBackend, Message
from botson.brain.history import History, approx_tokens

SUMMARY_WORDS = 40
"""Longest summary asked for, words."""
SUMMARY_TOKENS = 90
"""Tokens the summary may use."""
SUMMARY_TIMEOUT_S = 60.0
"""Longest a summary may take before it is given up (the oldest turns are then dropped as before)."""
USER_ALLOWANCE_TOKENS = 60
"""Room kept for the next utterance when judging whether the history still fits."""
EXTRA_EXCHANGES = 2
"""Summarise this many exchanges beyond the overflow, so it is not needed again next turn."""
_SYSTEM = (f"Summarise the conversation below in at most {SUMMARY_WORDS} words. Keep every fact the person "
           "gave about themselves (name, family, work, likes) and what they asked for. Plain text only.")


def overflow(history: History, prompt: list[Message], context_tokens: int, reply_tokens: int) -> int:
    """How many of the oldest exchanges the next turn would drop for lack of room (0: all fit)."""
    room = (context_tokens - reply_tokens - USER_ALLOWANCE_TOKENS - sum(approx_tokens(m) for m in prompt)
            - approx_tokens({"content": history.summary}))
    kept = 0
    for user_msg, reply_msg in reversed(history.exchanges):
        room -= approx_tokens(user_msg) + approx_tokens(reply_msg)
        if room < 0:
            break
        kept += 1
    return len(history.exchanges) - kept


def summary_request(history: History, count: int) -> list[Message]:
    """The messages asking for a summary of the earlier summary and the oldest `count` exchanges."""
    lines = [f"Earlier: {history.summary}"] if history.summary else []
    for user_msg, reply_msg in history.shown("marked")[:count]:  # a cut reply marked as cut, one for one
        lines += [f"Person: {user_msg['content']}", f"Botson: {_said(reply_msg['content'])}"]
    return [{"role": "system", "content": _SYSTEM}, {"role": "user", "content": "\n".join(lines)}]


def _said(assistant_json: str) -> str:
    """The spoken text of a stored assistant reply (the history keeps the JSON)."""
    try:
        return str(json.loads(assistant_json).get("Response", assistant_json))
    except (ValueError, AttributeError):
        return assistant_json


def clean_summary(text: str) -> str:
    """The model's summary on one line, held to about SUMMARY_WORDS words."""
    words = " ".join(text.replace("\n", " ").split()).split()
    return " ".join(words[: int(SUMMARY_WORDS * 1.5)])


async def summarise(backend: ChatBackend, history: History, count: int) -> None:
    """Ask the backend for a summary and fold the oldest `count` exchanges into it (unchanged on failure)."""
    messages = summary_request(history, count)
    exchanges = history.exchanges[:count]
    parts: list[str] = []
    stream = backend.stream(messages, None, SUMMARY_TOKENS)
    try:
        async with asyncio.timeout(SUMMARY_TIMEOUT_S):
            async for delta in stream:
                parts.append(delta)
    finally:
        with contextlib.suppress(Exception):
            await stream.aclose()  # type: ignore[attr-defined]
    summary = clean_summary("".join(parts))
    if summary and history.exchanges[:count] == exchanges:  # the history did not move on meanwhile
        history.compact(count, summary)


class Summariser:
    """Runs at most one summary in the background; a reply that starts cancels it."""

    def __init__(self) -> None:
        self._task: asyncio.Task[None] | None = None
        self.done = 0
        """Summaries folded in (for tests and the eval)."""

    def maybe_start(self, backend: ChatBackend, history: History, prompt: list[Message], reply_tokens: int) -> None:
        """Start a summary when the history no longer fits the backend's context window."""
        if self.running:
            return
        count = overflow(history, prompt, backend.context_tokens, reply_tokens)
        if count <= 0:
            return
        count = min(count + EXTRA_EXCHANGES, len(history.exchanges) - 1)
        if count <= 0:
            return
        with contextlib.suppress(RuntimeError):  # no running loop: nothing to summarise in the background
            self._task = asyncio.get_running_loop().create_task(self._run(backend, history, count))

    async def _run(self, backend: ChatBackend, history: History, count: int) -> None:
        """One summary; failures leave the history as it was (the oldest turns are dropped as before)."""
        with contextlib.suppress(Exception):
            before = history.summary
            await summarise(backend, history, count)
            self.done += history.summary != before

    @property
    def running(self) -> bool:
        """True while a summary is being written."""
        return self._task is not None and not self._task.done()

    def cancel(self) -> None:
        """Stop a running summary (a reply needs the model)."""
        if self.running:
            assert self._task is not None
            self._task.cancel()

    async def wait(self) -> None:
        """Wait for a running summary to finish (tests, the eval)."""
        if self._task is not None:
            with contextlib.suppress(asyncio.CancelledError):
                await self._task
