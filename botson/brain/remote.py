"""Remote chat models through the openai SDK: OpenAI, Azure OpenAI, and any OpenAI-compatible server.

Streaming, with the reply schema as `response_format` where the server takes
it (downgraded to json_object, then to plain text, on a 400 that says it is
unsupported). Reasoning models (GPT-5 family, o-series) get
max_completion_tokens and reasoning_effort instead of max_tokens and
temperature; a 400 refusing either kind switches once (model_params.py).
Transient failures (429 honouring Retry-After, 5xx, connection
errors) are retried with backoff, and after a request failed every retry the
model gets no retries for DOWN_COOLDOWN_S (a model that is down costs each turn
one quick attempt, not the whole backoff); a stall (no data for stall_timeout_s)
is not retried; 401, 403,
404 and a missing key fail at once with one clear line. Keys never appear in
messages: they are registered with redact() and never formatted.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import random
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

from botson.brain.base import BackendError, Message
from botson.brain.model_params import ModelParams
from botson.brain.redact import redact, register_secret

FORMATS = ("json_schema", "json_object", "none")
"""response_format modes, best first; a server that refuses one gets the next."""
BACKOFF_BASE_S = 0.5
BACKOFF_MAX_S = 8.0
RETRY_AFTER_MAX_S = 15.0
"""A longer Retry-After is not waited for: the fallback answers instead."""
DOWN_COOLDOWN_S = 30.0
"""After a request failed every retry, later ones get no retries for this long (the fallback answers at once)."""
LOCAL_KEY = "not-needed"
"""Placeholder key for local servers (Ollama, llama.cpp) that take none."""


@dataclass(frozen=True)
class RemoteSettings:
    """How to reach one remote model, and how patient to be."""

    model: str
    """Model name (OpenAI-compatible) or deployment name (Azure)."""
    key_env: str
    """Environment variable holding the key (never the key itself)."""
    base_url: str = ""
    """OpenAI-compatible base URL; empty is api.openai.com."""
    azure_endpoint: str = ""
    azure_api_version: str = ""
    key_required: bool = True
    """False for local servers, which run without a key."""
    context_tokens: int = 16384
    temperature: float = 0.3
    reasoning_effort: str = ""
    """For reasoning models; empty: the lowest the model accepts."""
    connect_timeout_s: float = 5.0
    stall_timeout_s: float = 10.0
    """Longest silence while waiting for the next chunk, seconds."""
    max_retries: int = 2

    @property
    def is_azure(self) -> bool:
        """True for Azure OpenAI (endpoint + deployment + API version)."""
        return bool(self.azure_endpoint)

    @property
    def where(self) -> str:
        """Host the model is served from, without any credentials in the URL."""
        url = self.azure_endpoint or self.base_url or "https://api.openai.com/v1"
        parts = urlsplit(url)
        return parts.hostname + (f":{parts.port}" if parts.port else "") if parts.hostname else url


def backoff_s(attempt: int, retry_after_s: float | None) -> float:
    """Wait before retry `attempt` (0-based): the server's Retry-After, else exponential with jitter."""
    if retry_after_s is not None:
        return max(retry_after_s, 0.0)
    return min(BACKOFF_BASE_S * 2**attempt, BACKOFF_MAX_S) * random.uniform(0.8, 1.2)


def _retry_after_s(exc: Any) -> float | None:
    """Retry-After of a 429 (seconds or retry-after-ms), or None."""
    headers = getattr(getattr(exc, "response", None), "headers", None) or {}
    try:
        if "retry-after-ms" in headers:
            return float(headers["retry-after-ms"]) / 1000
        if "retry-after" in headers:
            return float(headers["retry-after"])
    except ValueError:
        return None
    return None


class RemoteBackend:
    """A chat model behind an OpenAI-style HTTP API, streamed through the openai SDK."""

    def __init__(self, settings: RemoteSettings, client_factory: Callable[[], Any] | None = None) -> None:
        self.settings = settings
        kind = "azure" if settings.is_azure else "openai"
        self.name = f"{kind}:{settings.model}@{settings.where}" if settings.base_url else f"{kind}:{settings.model}"
        self.context_tokens = settings.context_tokens
        self.format = FORMATS[0]
        self.params = ModelParams(settings.model, settings.temperature, settings.reasoning_effort)
        """Classic or reasoning parameters, as the name says and the server teaches."""
        self._key = os.environ.get(settings.key_env, "")
        register_secret(self._key)
        self._client: Any = None
        self._down_until_s = 0.0
        """Monotonic time until which this model counts as down (one attempt, no retries)."""
        self._client_factory = client_factory or self._make_client
        self.retried: list[str] = []
        """The retries of the latest stream, one line each (the brain puts them in the turn's `repaired`)."""
        self.finish_reason = ""
        """Why the latest stream ended, as the server said: 'stop', 'length' (max_tokens cut it), or ''."""

    def missing_key(self) -> str | None:
        """One line naming the unset variable, or None when the key is there (or not needed)."""
        if self._key or not self.settings.key_required:
            return None
        return (f"the API key for {self.name} is missing: set the environment variable "
                f"{self.settings.key_env}, or choose another brain.model")

    def warm(self) -> None:
        """Build the SDK client and its chat resource now (robot start), not on the first turn's request: the
        first request paid 100 to 300 ms for them. Sends nothing; without a key, builds nothing."""
        if self._client is None and self.missing_key() is None:
            self._client = self._client_factory()
            _ = self._client.chat.completions  # the SDK imports the chat resources on first access

    def _make_client(self) -> Any:
        """AsyncOpenAI or AsyncAzureOpenAI with our timeouts and no SDK retries (we retry ourselves)."""
        import openai

        s = self.settings
        timeout = openai.Timeout(s.stall_timeout_s, connect=s.connect_timeout_s)
        key = self._key or LOCAL_KEY
        if s.is_azure:
            return openai.AsyncAzureOpenAI(azure_endpoint=s.azure_endpoint, api_version=s.azure_api_version,
                                           api_key=key, timeout=timeout, max_retries=0)
        return openai.AsyncOpenAI(base_url=s.base_url or None, api_key=key, timeout=timeout, max_retries=0)

    async def stream(self, messages: list[Message], schema: dict[str, Any] | None,
                     max_tokens: int) -> AsyncIterator[str]:
        """Deltas of the reply, retrying transient failures that happen before the first one."""
        problem = self.missing_key()
        if problem:
            raise BackendError(problem)
        loop = asyncio.get_running_loop()
        retries = self.settings.max_retries if loop.time() >= self._down_until_s else 0
        self.retried = []
        self.finish_reason = ""
        for attempt in range(retries + 1):
            started = False
            try:
                async for delta in self._once(messages, schema, max_tokens):
                    started = True
                    yield delta
                self._down_until_s = 0.0
                return
            except BackendError as exc:
                wait_s = backoff_s(attempt, exc.retry_after_s)
                if started or not exc.transient or attempt == retries or wait_s > RETRY_AFTER_MAX_S:
                    if exc.transient and not started:
                        self._down_until_s = loop.time() + DOWN_COOLDOWN_S
                    raise
                self.retried.append(f"{self.name}: retried after {exc} (waited {wait_s:.1f} s)")
            await asyncio.sleep(wait_s)

    async def _once(self, messages: list[Message], schema: dict[str, Any] | None,
                    max_tokens: int) -> AsyncIterator[str]:
        """One request; a refused response_format is downgraded and retried here, free."""
        if self._client is None:
            self._client = self._client_factory()
        while True:
            request = self._request(messages, schema, max_tokens)
            try:
                stream = await self._client.chat.completions.create(**request)
            except Exception as exc:  # noqa: BLE001 - classified into a BackendError below
                if self._adapt(exc) or self._downgrade(exc, request):
                    continue
                raise self._error(exc) from None
            break
        try:
            async for chunk in stream:
                self.finish_reason = _finish_reason(chunk) or self.finish_reason
                text = _chunk_text(chunk)
                if text:
                    yield text
        except Exception as exc:  # noqa: BLE001 - a broken stream is a backend failure
            raise self._error(exc, streaming=True) from None
        finally:
            close = getattr(stream, "close", None)
            if close:
                with contextlib.suppress(Exception):  # closing a broken stream may fail too
                    await close()

    def _request(self, messages: list[Message], schema: dict[str, Any] | None, max_tokens: int) -> dict[str, Any]:
        """Arguments of chat.completions.create for the current response_format mode."""
        request: dict[str, Any] = {"model": self.settings.model, "messages": messages, "stream": True,
                                   **self.params.request(max_tokens)}
        if schema and self.format == "json_schema":
            request["response_format"] = {"type": "json_schema",
                                          "json_schema": {"name": "reply", "schema": schema, "strict": True}}
        elif schema and self.format == "json_object":
            request["response_format"] = {"type": "json_object"}
        return request

    def _adapt(self, exc: Exception) -> bool:
        """On a 400 refusing a sampling parameter, switch family (or effort); True when it changed."""
        return getattr(exc, "status_code", None) == 400 and self.params.learn(str(exc))

    def _downgrade(self, exc: Exception, request: dict[str, Any]) -> bool:
        """On a 400 about response_format, fall back to the next mode; True if there was one."""
        if getattr(exc, "status_code", None) != 400 or "response_format" not in request:
            return False
        text = str(exc).lower()
        if not any(word in text for word in ("response_format", "json_schema", "json_object", "not supported",
                                             "unsupported", "schema")):
            return False
        self.format = FORMATS[FORMATS.index(self.format) + 1]
        return True

    def _error(self, exc: Exception, streaming: bool = False) -> BackendError:
        """A one-line BackendError for an SDK or stream failure; transient when retrying may help."""
        status = getattr(exc, "status_code", None)
        s, where = self.settings, self.settings.where
        what = "deployment" if s.is_azure else "model"
        if status == 401:
            return BackendError(f"401 unauthorized: {where} refused the key in {s.key_env}; check it")
        if status == 403:
            return BackendError(f"403 forbidden: the key in {s.key_env} may not use {what} '{s.model}'")
        if status == 404:
            return BackendError(f"404 not found: {what} '{s.model}' does not exist at {where}; check brain.model")
        if status == 429:
            return BackendError(f"429 rate limited by {where}", transient=True, retry_after_s=_retry_after_s(exc))
        if isinstance(status, int) and status >= 500:
            return BackendError(f"{status} server error from {where}", transient=True)
        if isinstance(status, int):
            return BackendError(f"{status} from {where}: {redact(_first_line(exc))}")
        name = type(exc).__name__
        if "Timeout" in name:
            # Not retried: the person has already waited stall_timeout_s in silence; the fallback answers.
            return BackendError(f"{where} timed out (no data for {s.stall_timeout_s:g} s)")
        if "Connection" in name or "RemoteProtocol" in name:
            what = "the connection to {} broke mid-reply" if streaming else "cannot connect to {}"
            return BackendError(what.format(where), transient=True)
        return BackendError(f"malformed reply stream from {where} ({name}: {redact(_first_line(exc))})")

    def close(self) -> None:
        """Drop the client (its connections close with it)."""
        self._client = None


def _first_line(exc: Exception) -> str:
    """The first line of an exception's text, kept short."""
    text = str(exc).strip().splitlines()
    return text[0][:200] if text else ""


def _finish_reason(chunk: Any) -> str:
    """The finish_reason a streamed chunk carries ('' for most chunks, which carry none)."""
    choices = getattr(chunk, "choices", None) or []
    return str(getattr(choices[0], "finish_reason", None) or "") if choices else ""


def _chunk_text(chunk: Any) -> str:
    """The content delta of one streamed chunk ('' for role, usage or filter chunks)."""
    choices = getattr(chunk, "choices", None) or []
    if not choices:
        return ""
    delta = getattr(choices[0], "delta", None)
    return getattr(delta, "content", None) or ""
