"""Warming the engines at robot start, so the first turn is not the slow, cold one.

The recogniser and the voice run once, the openai SDK's lazy imports and client are
made before a cloud model's first request, and an in-process model reads the pre-prompt
into its KV cache with one constrained token.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib
from collections.abc import Sequence
from typing import Any

from botson.audio import Audio
from botson.brain.base import ChatBackend
from botson.brain.brain import Brain
from botson.ears.base import SpeechToText
from botson.profile import Profile
from botson.voice.base import TextToSpeech

WARM_UP_TEXT = "Hello."
WARM_UP_AUDIO_MS = 500
"""Audio run through the recogniser at start (first inferences allocate and are slow)."""
REMOTE_KINDS = ("openai", "azure")
"""Backends that talk through the openai SDK, whose import is warmed at start."""
OPENAI_WARM_MODULES = ("openai", "openai.resources.chat.completions", "openai.types.chat", "openai._streaming")
"""The SDK imports these lazily on the first request: import them before the first turn."""
WARM_UP_LLM_S = 30.0
"""Longest wait for an in-process model's warm-up token, seconds."""


def warm_up_engines(tts: TextToSpeech, stt: SpeechToText | None, backends: Sequence[ChatBackend]) -> None:
    """Run the recogniser and the voice once, and make a cloud model's SDK ready (blocking: run in a thread)."""
    with contextlib.suppress(Exception):  # a warm-up failure shows up again in the turn
        tts.synthesize(WARM_UP_TEXT)
    if stt is not None:
        with contextlib.suppress(Exception):
            stt.transcribe(Audio.silence(WARM_UP_AUDIO_MS))
    if any(backend.name.split(":")[0] in REMOTE_KINDS for backend in backends):
        with contextlib.suppress(ImportError):  # 1-2 s, then 0.4 s more on the first request
            for module in OPENAI_WARM_MODULES:
                importlib.import_module(module)
        for backend in backends:
            with contextlib.suppress(Exception):  # the SDK client, built before the first turn needs it
                getattr(backend, "warm", lambda: None)()


async def warm_local_models(brain: Brain, profile: Profile) -> None:
    """One constrained token from each in-process model, so its pre-prompt is already in the KV cache."""
    for backend in brain.backends:
        if backend.name.startswith("embedded"):
            hello = brain.messages_for(WARM_UP_TEXT, backend.context_tokens,  # caches the pre-prompt
                                       reply_format=brain.reply_format_for(backend))
            with contextlib.suppress(Exception):
                await asyncio.wait_for(_first_delta(brain.open_stream(backend, hello, WARM_UP_TEXT, 1)),
                                       timeout=WARM_UP_LLM_S)


async def _first_delta(stream: Any) -> None:
    """Read one delta of a backend stream, then close it."""
    try:
        async for _delta in stream:
            break
    finally:
        await stream.aclose()
