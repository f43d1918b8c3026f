"""Build the Brain from botson.toml's [brain]: the model, then its fallbacks, each one line of config.

Model forms: `embedded` (in-process llama.cpp, offline), `openai:MODEL`
(api.openai.com, or the OpenAI-compatible server at brain.base_url),
`azure:DEPLOYMENT` (brain.azure_endpoint and brain.azure_api_version),
`ollama:MODEL` (Ollama on this machine), `http://HOST:PORT/v1|MODEL` (any
OpenAI-compatible server: vLLM, LM Studio, llama.cpp server), `gguf:PATH` (a
GGUF file run in-process like the embedded model), and the realtime
speech-to-speech models `realtime:MODEL` and `azure-realtime:DEPLOYMENT`
(answered by the realtime turn-taking; the fallbacks answer when it fails).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from botson.brain.base import ChatBackend
from botson.brain.brain import Brain
from botson.brain.realtime import RealtimeSettings
from botson.brain.remote import RemoteBackend, RemoteSettings
from botson.config import BrainConfig, Config
from botson.errors import ConfigError
from botson.profile import Profile

OLLAMA_URL = "http://localhost:11434/v1"
MODEL_FORMS = ("embedded, auto, gguf:PATH, openai:MODEL, azure:DEPLOYMENT, ollama:MODEL, http://HOST:PORT/v1|MODEL, "
               "realtime:MODEL, azure-realtime:DEPLOYMENT")
REALTIME_KINDS = ("realtime", "azure-realtime")


def is_realtime(spec: str) -> bool:
    """True for realtime:MODEL and azure-realtime:DEPLOYMENT."""
    kind, _, rest = spec.strip().partition(":")
    return kind in REALTIME_KINDS and bool(rest)


def realtime_settings(config: Config) -> RealtimeSettings | None:
    """The realtime model brain.model names, or None for a chat model."""
    brain = config.brain
    if not is_realtime(brain.model):
        return None
    kind, _, model = brain.model.strip().partition(":")
    common: dict[str, Any] = dict(model=model, voice=config.voice.realtime_voice, turn_detection=brain.realtime_turn_detection,
                  sentiment=brain.realtime_sentiment, connect_timeout_s=brain.connect_timeout_s,
                  first_audio_timeout_s=brain.realtime_first_audio_timeout_s, stall_timeout_s=brain.stall_timeout_s)
    if kind == "realtime":
        return RealtimeSettings(key_env=brain.api_key_env, base_url=brain.base_url, **common)
    endpoint = brain.azure_endpoint or os.environ.get("AZURE_OPENAI_ENDPOINT", "")
    if not endpoint:
        raise ConfigError(f"brain.model = {brain.model!r} needs brain.azure_endpoint (or $AZURE_OPENAI_ENDPOINT)")
    return RealtimeSettings(key_env=brain.azure_api_key_env, azure_endpoint=endpoint,
                            azure_api_version=brain.azure_realtime_api_version, **common)


def _remote(brain: BrainConfig, model: str, base_url: str, key_env: str, required: bool) -> RemoteSettings:
    """Settings of an OpenAI-compatible model from [brain]."""
    return RemoteSettings(model=model, key_env=key_env, base_url=base_url, key_required=required,
                          context_tokens=brain.remote_context_tokens, temperature=brain.temperature,
                          reasoning_effort=brain.reasoning_effort,
                          connect_timeout_s=brain.connect_timeout_s, stall_timeout_s=brain.stall_timeout_s,
                          max_retries=brain.max_retries)


def _is_openai(base_url: str) -> bool:
    """True for OpenAI's own API (which always needs a key)."""
    return not base_url or (urlsplit(base_url).hostname or "").endswith("openai.com")


def remote_settings(brain: BrainConfig, spec: str, where: str = "brain.model") -> RemoteSettings:
    """The RemoteSettings a model spec names; ConfigError naming the key and the forms otherwise."""
    kind, _, rest = spec.partition(":")
    if kind == "openai" and rest:
        return _remote(brain, rest, brain.base_url, brain.api_key_env, _is_openai(brain.base_url))
    if kind == "ollama" and rest:
        return _remote(brain, rest, brain.base_url or OLLAMA_URL, brain.api_key_env, False)
    if kind == "azure" and rest:
        endpoint = brain.azure_endpoint or os.environ.get("AZURE_OPENAI_ENDPOINT", "")
        if not endpoint:
            raise ConfigError(f"{where} = {spec!r} needs brain.azure_endpoint (or $AZURE_OPENAI_ENDPOINT), "
                              "e.g. https://NAME.openai.azure.com")
        settings = _remote(brain, rest, "", brain.azure_api_key_env, True)
        return RemoteSettings(**{**settings.__dict__, "azure_endpoint": endpoint,
                                 "azure_api_version": brain.azure_api_version})
    if kind in ("http", "https") and "|" in spec:
        url, _, model = spec.partition("|")
        if model:
            return _remote(brain, model, url, brain.api_key_env, _is_openai(url))
    raise ConfigError(f"{where} = {spec!r}: allowed values are {MODEL_FORMS}")


def make_backend(brain: BrainConfig, spec: str, where: str = "brain.model") -> ChatBackend:
    """One backend from a model spec."""
    if spec == "embedded" or spec.startswith("gguf:"):
        from botson.brain.embedded import EmbeddedBackend

        path = Path(spec.removeprefix("gguf:")).expanduser() if spec.startswith("gguf:") else None
        if path is not None and not path.is_file():
            raise ConfigError(f"{where} = {spec!r}: no such file")
        return EmbeddedBackend(model_path=path, context_tokens=brain.context_tokens, threads=brain.threads,
                               temperature=brain.temperature, seed=brain.seed,
                               repeat_penalty=brain.repeat_penalty, prompt_threads=brain.prompt_threads)
    return RemoteBackend(remote_settings(brain, spec, where))


def auto_spec(brain: BrainConfig) -> str:
    """brain.model = "auto": the best local server's model (or 'embedded'); says what it found on stderr."""
    from botson.brain.discover import chosen_spec, describe, discover
    from botson.brain.gguf_files import find_gguf

    found = discover(brain.auto_servers, chat_timeout_s=brain.timeout_s)
    if not any(c.usable for c in found):
        found += find_gguf(brain.auto_model_dirs)
    for line in describe(found):
        print(f"botson: brain.model = auto: {line}", file=sys.stderr)
    return chosen_spec(found)


def _auto_backend(brain: BrainConfig, spec: str) -> ChatBackend | None:
    """The model auto chose, or None (with a line saying why) when it fails to load: the embedded one follows."""
    try:
        return make_backend(brain, spec)
    except Exception as exc:  # noqa: BLE001 - a model found on disk may be anything; the embedded model still answers
        print(f"botson: brain.model = auto: {spec}: skipped (failed to load: {type(exc).__name__}: {exc})",
              file=sys.stderr)
        return None


def make_backends(brain: BrainConfig) -> list[ChatBackend]:
    """The model then its fallbacks, each built once, in order; with "auto" the chain always ends with the embedded model."""
    auto = brain.model.strip() == "auto"
    model = auto_spec(brain) if auto else brain.model
    specs: list[tuple[str, str]] = [] if is_realtime(model) else [(model, "brain.model")]
    specs += [(spec, f"brain.fallback[{i}]") for i, spec in enumerate(brain.fallback)]
    for spec, where in specs:  # every spec checked before any model loads (and is thrown away again)
        if is_realtime(spec) and where != "brain.model":
            raise ConfigError(f"{where} = {spec!r}: a realtime model cannot be a fallback; "
                              "use it as brain.model with chat models as fallbacks")
    seen: set[str] = set()
    backends: list[ChatBackend] = []
    for spec, where in specs:
        if spec not in seen:
            seen.add(spec)
            backend = _auto_backend(brain, spec) if auto and where == "brain.model" else \
                make_backend(brain, spec.strip(), where)
            backends += [backend] if backend else []
    if auto and "embedded" not in seen:
        backends.append(make_backend(brain, "embedded"))
    return backends


def make_brain(config: Config, profile: Profile) -> Brain:
    """The Brain for this config and profile, with its chain of backends."""
    return Brain(profile, make_backends(config.brain), reply_timeout_s=config.brain.timeout_s,
                 memory=config.brain.memory, memory_answers=config.brain.memory_answers,
                 reply_format=config.brain.reply_format, cut_replies=config.brain.cut_replies)
