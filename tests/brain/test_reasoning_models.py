"""GPT-5-family and o-series models: the parameters they take, learnt from the name or from the server's 400."""

from __future__ import annotations

import json

import pytest

from botson.bench.reference_server import ReferenceServer
from botson.brain.brain import Brain, reply_schema
from botson.brain.factory import make_brain
from botson.brain.model_params import ModelParams, lowest_effort, model_family
from botson.brain.remote import RemoteBackend, RemoteSettings
from botson.config import BrainConfig, Config
from botson.errors import ConfigError
from botson.events import ReplyDone, StageError
from botson.profile import load_profile

from .chatserver import ChatServer

PROFILE = load_profile("botson")
KEY_ENV = "BOTSON_TEST_KEY"


@pytest.fixture(scope="module")
def server():
    """The test chat server (its gpt-5 names answer like reasoning models)."""
    chat = ChatServer()
    yield chat
    chat.close()


@pytest.fixture(autouse=True)
def key(monkeypatch):
    """Any key: the test server checks none."""
    monkeypatch.setenv(KEY_ENV, "sk-test-reasoning-0123456789")


def _backend(server: ChatServer, model: str, effort: str = "") -> RemoteBackend:
    """A backend for one model of the test server."""
    return RemoteBackend(RemoteSettings(model=model, key_env=KEY_ENV, base_url=server.url, max_retries=0,
                                        reasoning_effort=effort, stall_timeout_s=2.0))


def _bodies(server: ChatServer, model: str) -> list[dict]:
    """Every request body the server saw for a model, in order."""
    return [r["body"] for r in server.requests if r["body"].get("model") == model]


async def _reply(backend: RemoteBackend) -> str:
    """The whole reply text."""
    messages = [{"role": "user", "content": "hi"}]
    return "".join([d async for d in backend.stream(messages, reply_schema(PROFILE), 60)])


def test_families_and_lowest_efforts():
    """Names say the family; the lowest effort is the one each generation accepts."""
    assert [model_family(m) for m in ("gpt-4o", "gpt-5", "gpt-5.2", "o3-mini", "gpt-5-chat-latest", "llama3.2")] \
        == ["classic", "reasoning", "reasoning", "reasoning", "classic", "classic"]
    assert [lowest_effort(m) for m in ("gpt-5", "gpt-5-mini", "gpt-5.1", "gpt-5.2", "o4-mini")] \
        == ["minimal", "minimal", "none", "none", "low"]
    assert ModelParams("gpt-4o", 0.3).request(50) == {"max_tokens": 50, "temperature": 0.3}
    assert ModelParams("gpt-5.2", 0.3).request(50) == {"max_completion_tokens": 50, "reasoning_effort": "none"}
    assert ModelParams("gpt-5", 0.3, effort="high").request(9)["reasoning_effort"] == "high"


async def test_known_reasoning_model_is_asked_right_the_first_time(server):
    """gpt-5-mini: max_completion_tokens and its lowest effort, no temperature: one request."""
    assert "Hello" in await _reply(_backend(server, "gpt-5-mini"))
    (body,) = _bodies(server, "gpt-5-mini")
    assert body["max_completion_tokens"] == 60 and body["reasoning_effort"] == "minimal"
    assert "temperature" not in body and "max_tokens" not in body


async def test_unknown_deployment_adapts_once_on_the_400_and_remembers(server):
    """'thinker' is asked like GPT-4o, refused, then learns the family and the effort; the next turn is right at once."""
    backend = _backend(server, "thinker")
    assert "Hello" in await _reply(backend)
    assert "Hello" in await _reply(backend)
    bodies = _bodies(server, "thinker")
    assert ["max_tokens" in b for b in bodies] == [True, False, False, False]
    assert [b.get("reasoning_effort") for b in bodies] == [None, "none", "minimal", "minimal"]
    assert backend.params.family == "reasoning"


async def test_refused_effort_steps_up_to_one_the_model_lists(server):
    """'none' refused by a GPT-5 model: the next effort it lists ('minimal') is used."""
    backend = _backend(server, "gpt-5-mini", effort="none")
    assert "Hello" in await _reply(backend)
    assert [b["reasoning_effort"] for b in _bodies(server, "gpt-5-mini")][-2:] == ["none", "minimal"]
    assert backend.params.effort == "minimal"


async def test_configured_effort_is_sent(server):
    """brain.reasoning_effort reaches the request."""
    assert "Hello" in await _reply(_backend(server, "gpt-5.2", effort="low"))
    assert _bodies(server, "gpt-5.2")[-1]["reasoning_effort"] == "low"


async def test_classic_model_named_like_gpt5_switches_back(server):
    """A GPT-4o deployment named 'gpt-5-but-classic' refuses reasoning_effort: temperature and max_tokens again."""
    backend = _backend(server, "gpt-5-but-classic")
    assert "Hello" in await _reply(backend)
    bodies = _bodies(server, "gpt-5-but-classic")
    assert "reasoning_effort" in bodies[0] and bodies[1]["max_tokens"] == 60 and "temperature" in bodies[1]


async def test_the_turn_is_not_lost_against_the_reasoning_reference_server():
    """The bench's reference server in reasoning mode: a brain on an unknown deployment answers the first turn."""
    with ReferenceServer(ttft_ms=0, tokens_per_s=2000, reasoning=True) as reference:
        backend = RemoteBackend(RemoteSettings(model="my-deployment", key_env=KEY_ENV, base_url=reference.base_url,
                                               max_retries=0))
        events = [e async for e in Brain(PROFILE, [backend]).respond("Hello there!", 1)]
        assert not [e for e in events if isinstance(e, StageError)]
        done = events[-1]
        assert isinstance(done, ReplyDone) and done.sentiment == "greeting" and done.model.startswith("openai:")
        assert "max_tokens" in reference.requests[0] and "max_completion_tokens" in reference.requests[1]


def test_reasoning_effort_config_is_validated():
    """A wrong brain.reasoning_effort names the allowed values."""
    from botson.config import load_config

    with pytest.raises(ConfigError, match="brain.reasoning_effort.*minimal"):
        load_config(None, {"brain.reasoning_effort": "max"})
    config = Config(brain=BrainConfig(model="openai:gpt-5.2", reasoning_effort="medium", fallback=()))
    backend = make_brain(config, PROFILE).backends[0]
    assert isinstance(backend, RemoteBackend) and backend.params.request(1)["reasoning_effort"] == "medium"
    assert json.dumps(backend.params.request(1))
