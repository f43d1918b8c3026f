"""Summaries: once the dialogue outgrows the context, the oldest turns are folded into a summary between turns."""

from __future__ import annotations

import asyncio
import dataclasses
import json
from collections.abc import AsyncIterator
from typing import Any

from botson.brain.base import Message
from botson.brain.brain import Brain
from botson.brain.embedded import EmbeddedBackend
from botson.brain.history import History
from botson.brain.summary import overflow
from botson.profile import Profile, load_profile

SHORT = Profile(name="short", preprompt="You are Botson, a friendly robot. Reply in one short sentence.",
                sentiments=load_profile("botson").sentiments)


class SummaryAwareBackend:
    """Replies to turns, and to summary requests with a fixed summary, after `summary_delay_s`."""

    def __init__(self, context_tokens: int = 400, summary_delay_s: float = 0.0) -> None:
        self.name = "fake"
        self.context_tokens = context_tokens
        self.summary_delay_s = summary_delay_s
        self.requests: list[list[Message]] = []
        self.summaries_asked = 0

    async def stream(self, messages: list[Message], schema: dict[str, Any] | None,
                     max_tokens: int) -> AsyncIterator[str]:
        """A summary (no schema) or a JSON reply."""
        self.requests.append(list(messages))
        if schema is None:
            self.summaries_asked += 1
            await asyncio.sleep(self.summary_delay_s)
            yield "Jo said their name is Jo and that they like kites."
            return
        yield json.dumps({"Sentiment": "happy", "Response": "That sounds lovely, tell me more about it."})

    def close(self) -> None:
        """Nothing to free."""


async def _talk(brain: Brain, lines: list[str]) -> None:
    """Say each line, letting any summary finish before the next (the person is speaking meanwhile)."""
    for number, line in enumerate(lines, start=1):
        async for _ in brain.respond(line, number):
            pass
        await brain.summariser.wait()


LINES = [f"My name is Jo and this is thing number {i} I want to tell you about kites." for i in range(12)]


def test_overflow_counts_the_exchanges_that_no_longer_fit():
    """No overflow for a short history; the oldest ones once it outgrows the window."""
    history = History()
    history.add("hi", "hello")
    assert overflow(history, [{"role": "system", "content": "x"}], 400, 100) == 0
    for _ in range(30):
        history.add("a longer line " * 5, "a longer answer " * 5)
    assert 0 < overflow(history, [{"role": "system", "content": "x"}], 400, 100) < 30


async def test_old_turns_become_a_summary_in_the_note_not_dropped():
    """The summary replaces the oldest exchanges and is in the next prompt's system note."""
    backend = SummaryAwareBackend()
    brain = Brain(SHORT, [backend])
    await _talk(brain, LINES)
    assert backend.summaries_asked >= 1 and brain.summariser.done >= 1
    assert brain.history.summary.startswith("Jo said")
    assert len(brain.history.exchanges) < len(LINES)
    messages = brain.messages_for("And then?", backend.context_tokens)
    assert "Earlier in this conversation: Jo said" in messages[-2]["content"]
    asked = next(r for r in backend.requests if r[0]["content"].startswith("Summarise"))
    assert "Person: My name is Jo" in asked[1]["content"]


async def test_a_reply_that_starts_cancels_the_summary():
    """A summary still running when the person speaks again is stopped; the history is left as it was."""
    backend = SummaryAwareBackend(summary_delay_s=30.0)
    brain = Brain(SHORT, [backend])
    for number, line in enumerate(LINES, start=1):
        async for _ in brain.respond(line, number):
            pass
        await asyncio.sleep(0.01)  # the summary starts while the person speaks
    assert backend.summaries_asked >= 2 and brain.summariser.done == 0 and brain.history.summary == ""
    assert brain.summariser.running  # started again after the last reply; a new conversation stops it
    brain.new_conversation()
    await asyncio.sleep(0.01)
    assert not brain.summariser.running


async def test_the_embedded_model_writes_the_summary():
    """SmolLM2 in a 384-token window, replies of about 10 words: the same model summarises the oldest turns."""
    backend = EmbeddedBackend(context_tokens=384, seed=3, temperature=0.2)
    long_lines = [f"{line} It has a long tail, bright red and yellow stripes, and it flies best on windy days "
                  "at the beach near my house." for line in LINES[:4]]
    try:
        brain = Brain(dataclasses.replace(SHORT, word_budget=10), [backend], reply_timeout_s=120)
        await _talk(brain, long_lines)
        assert brain.summariser.done >= 1
        assert len(brain.history.summary.split()) >= 3
        assert brain.history.summary in brain.messages_for("Hi", 384)[-2]["content"]
    finally:
        backend.close()
