"""The brain a benchmark run uses: the reference cloud model (through the OpenAI backend) or the embedded one.

The brain comes from botson.brain.factory.make_brain when that exists (so the
benchmark measures the real OpenAI-compatible backend); until it does, a small
streaming client here stands in for it.
"""

from __future__ import annotations

import os
from collections.abc import AsyncIterator
from dataclasses import replace
from typing import Any

from botson.brain.base import BackendError, Message
from botson.brain.brain import Brain
from botson.config import Config
from botson.profile import Profile

REFERENCE_KEY_ENV = "BOTSON_REFERENCE_API_KEY"
"""The reference server takes any key; the OpenAI client insists on having one."""
REFERENCE_MODEL = "botson-reference"
MODELS = ("reference", "embedded")


def bench_config(base: Config, model: str, base_url: str = "", llm_threads: int = 0) -> Config:
    """The run's config: base, with the brain pointed at the reference server or the embedded model.

    llm_threads > 0 overrides brain.threads for the embedded model (on 2 busy cores one
    thread is several times faster than two: llama.cpp's threads spin-wait for each other).
    """
    if model not in MODELS:
        raise ValueError(f"model {model!r}: allowed values are {', '.join(MODELS)}")
    if model == "reference":
        os.environ.setdefault(REFERENCE_KEY_ENV, "reference")
        brain = replace(base.brain, model=f"openai:{REFERENCE_MODEL}", base_url=base_url,
                        api_key_env=REFERENCE_KEY_ENV, fallback=())
    else:
        brain = replace(base.brain, model="embedded", fallback=(),
                        threads=llm_threads if llm_threads > 0 else base.brain.threads)
    return replace(base, brain=brain, body=replace(base.body, uri="sim://"))


def make_bench_brain(config: Config, profile: Profile) -> Brain:
    """The brain for this config, from the brain package's factory when it has one."""
    try:
        from botson.brain.factory import make_brain
    except ImportError:
        return _standin_brain(config, profile)
    return make_brain(config, profile)


def _standin_brain(config: Config, profile: Profile) -> Brain:
    """Brain with the embedded backend or the stand-in OpenAI client (no factory yet)."""
    if config.brain.model == "embedded":
        from botson.brain.embedded import EmbeddedBackend

        brain = config.brain
        return Brain(profile, [EmbeddedBackend(context_tokens=brain.context_tokens, threads=brain.threads,
                                               temperature=brain.temperature, seed=brain.seed,
                                               prompt_threads=brain.prompt_threads)])
    return Brain(profile, [StreamingChatClient(config.brain.base_url, config.brain.model.split(":", 1)[-1],
                                               os.environ.get(config.brain.api_key_env, "none"))])


class StreamingChatClient:
    """Minimal OpenAI-compatible streaming backend (stand-in until the brain's own backend lands)."""

    context_tokens = 128000

    def __init__(self, base_url: str, model: str, api_key: str, timeout_s: float = 20.0) -> None:
        import openai

        self.name = f"openai:{model}"
        self.model = model
        self._client = openai.AsyncOpenAI(base_url=base_url, api_key=api_key, timeout=timeout_s, max_retries=0)

    async def stream(self, messages: list[Message], schema: dict[str, Any] | None,
                     max_tokens: int) -> AsyncIterator[str]:
        """Deltas of the reply's content."""
        import openai

        try:
            chunks = await self._client.chat.completions.create(
                model=self.model, messages=messages, max_tokens=max_tokens, stream=True)  # type: ignore[arg-type]
            async for chunk in chunks:  # type: ignore[union-attr]
                if chunk.choices and chunk.choices[0].delta.content:
                    yield chunk.choices[0].delta.content
        except openai.OpenAIError as exc:
            raise BackendError(str(exc), transient=True) from exc

    def close(self) -> None:
        """Nothing to free (the HTTP pool closes with the process)."""
