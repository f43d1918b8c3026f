"""brain.model = "auto": the best chat model on a local OpenAI-compatible server, else a GGUF file, else the embedded one.

At start, each usual loopback server (Ollama 11434, LM Studio 1234, llama.cpp
8080, vLLM 8000, or brain.auto_servers) is asked `GET /v1/models`; the models
are ranked (chat models only, the larger first, instruction-tuned first), and
the best one that answers a one-word chat request is used. A server that lists
models but fails on chat is skipped with a line saying why.
"""

from __future__ import annotations

import json
import re
import urllib.error
import urllib.request
from dataclasses import dataclass
from typing import Any

from botson.config import AUTO_SERVERS

LIST_TIMEOUT_S = 0.5
"""A loopback server that does not answer /v1/models this fast is taken as absent."""
NOT_CHAT = re.compile(r"embed|whisper|tts|rerank|bge-|clip|moderation|dall-e|stable-diffusion|minilm", re.I)
_SIZE = re.compile(r"(?<![\d.])(\d+(?:\.\d+)?)\s*([bm])(?![a-z])", re.I)


@dataclass(frozen=True)
class Candidate:
    """One model a local server lists, and what the check found."""

    base_url: str
    model: str
    usable: bool = False
    why: str = ""
    """Why it was skipped, or '' when usable."""

    @property
    def spec(self) -> str:
        """The brain.model spec that names it (gguf:PATH for a file on disk)."""
        return f"{self.base_url}|{self.model}" if self.base_url else f"gguf:{self.model}"


def named_size_billions(model: str) -> float | None:
    """The parameter count a model's name gives ('llama3.1:8b' → 8, 'SmolLM2-135M' → 0.135), or None."""
    sizes = [float(n) / (1000 if unit.lower() == "m" else 1) for n, unit in _SIZE.findall(model)]
    return max(sizes) if sizes else None


def size_billions(model: str) -> float:
    """The parameter count a model's name gives; 1 if none (for ranking)."""
    named = named_size_billions(model)
    return 1.0 if named is None else named


SMALL_MODEL_BILLIONS = 2.0
"""Below this many parameters (by name) a model counts as small: memory's rules answer its ask-backs."""


def is_small_model(backend_name: str) -> bool:
    """True for a backend whose model is small by its name ('embedded:SmolLM2-135M…', 'ollama:qwen2.5:0.5b').

    An in-process model without a size in its name counts as small (this machine runs only small ones in
    process); a server's model without one (gpt-4o, mistral) counts as capable."""
    size = named_size_billions(backend_name)
    if size is None:
        return backend_name.startswith("embedded:")
    return size < SMALL_MODEL_BILLIONS


def rank_key(model: str) -> tuple[float, bool]:
    """Sort key, best first when reversed: size, then instruction-tuned."""
    return size_billions(model), bool(re.search(r"instruct|chat|-it\b|:it\b", model, re.I))


def list_models(base_url: str, timeout_s: float = LIST_TIMEOUT_S) -> list[str]:
    """Model ids a server lists at /v1/models ([] when nothing answers there)."""
    try:
        with urllib.request.urlopen(f"{base_url.rstrip('/')}/models", timeout=timeout_s) as response:
            data = json.loads(response.read(1_000_000))
    except (OSError, ValueError):
        return []
    rows = data.get("data") if isinstance(data, dict) else None
    return [str(row["id"]) for row in rows or [] if isinstance(row, dict) and row.get("id")]


def chat_problem(base_url: str, model: str, timeout_s: float) -> str:
    """'' when the model answers a tiny chat request, else one line saying why not."""
    body = json.dumps({"model": model, "max_tokens": 4, "temperature": 0,
                       "messages": [{"role": "user", "content": "Say OK."}]}).encode()
    request = urllib.request.Request(f"{base_url.rstrip('/')}/chat/completions", data=body,
                                     headers={"Content-Type": "application/json",
                                              "Authorization": "Bearer not-needed"})
    try:
        with urllib.request.urlopen(request, timeout=timeout_s) as response:
            reply: Any = json.loads(response.read(1_000_000))
        reply["choices"][0]["message"]
    except urllib.error.HTTPError as exc:
        return f"chat failed with HTTP {exc.code}"
    except (OSError, TimeoutError):
        return f"no chat reply within {timeout_s:g} s"
    except (ValueError, KeyError, IndexError, TypeError):
        return "chat reply is not an OpenAI chat completion"
    return ""


def discover(servers: tuple[str, ...] = AUTO_SERVERS, chat_timeout_s: float = 20.0) -> list[Candidate]:
    """Every listed chat model, best first, the first usable one checked (and any failing before it)."""
    listed = [(url, model) for url in servers for model in list_models(url) if not NOT_CHAT.search(model)]
    listed.sort(key=lambda pair: rank_key(pair[1]), reverse=True)
    found: list[Candidate] = []
    chosen = False
    failed: set[str] = set()
    for url, model in listed:
        if chosen or url in failed:
            why = "a better model was chosen" if chosen else "its server failed on chat"
            found.append(Candidate(url, model, why=why))
            continue
        problem = chat_problem(url, model, chat_timeout_s)
        if problem.startswith("no chat reply"):
            failed.add(url)  # a stalled server is not asked again for each of its models
        found.append(Candidate(url, model, usable=not problem, why=problem))
        chosen = not problem
    return found


def describe(found: list[Candidate]) -> list[str]:
    """One line per candidate, for the start banner and `botson doctor`."""
    if not found:
        return ["no local OpenAI-compatible server lists a chat model and no GGUF file was found; "
                "using the embedded model"]
    lines = [f"{c.model} {f'at {c.base_url}' if c.base_url else 'on disk'}: "
             + ("chosen" if c.usable else f"skipped ({c.why})") for c in found]
    return lines if any(c.usable for c in found) else [*lines, "none usable; using the embedded model"]


def chosen_spec(found: list[Candidate]) -> str:
    """The spec of the chosen model, or 'embedded'."""
    return next((c.spec for c in found if c.usable), "embedded")
