"""The remote backend through the openai SDK, against a local server that fails on purpose."""

from __future__ import annotations

import contextlib
import json
import time

import pytest

from botson.brain.base import BackendError
from botson.brain.brain import Brain, reply_schema
from botson.brain.factory import make_brain, remote_settings
from botson.brain.remote import RemoteBackend, RemoteSettings
from botson.brain.scripted import ScriptedBackend
from botson.config import BrainConfig, Config
from botson.errors import ConfigError
from botson.events import ReplyDone, StageError
from botson.profile import load_profile

from .chatserver import ChatServer

PROFILE = load_profile("botson")
KEY_ENV = "BOTSON_TEST_KEY"
KEY = "sk-test-ThisIsASecretKey1234567890"


@pytest.fixture(scope="module")
def server():
    """The misbehaving chat server, one per module."""
    chat = ChatServer(stall_s=3.0)
    yield chat
    chat.close()


@pytest.fixture(autouse=True)
def key(monkeypatch):
    """A fake API key in the environment, as a user would export it."""
    monkeypatch.setenv(KEY_ENV, KEY)


def _backend(server: ChatServer, model: str, **overrides) -> RemoteBackend:
    """A remote backend for one behaviour of the test server."""
    settings = dict(model=model, key_env=KEY_ENV, base_url=server.url, key_required=True,
                    stall_timeout_s=1.0, connect_timeout_s=2.0, max_retries=2)
    return RemoteBackend(RemoteSettings(**{**settings, **overrides}))


async def _text(backend: RemoteBackend) -> str:
    """The whole reply."""
    messages = [{"role": "user", "content": "hi"}]
    return "".join([d async for d in backend.stream(messages, reply_schema(PROFILE), 60)])


async def _events(brain: Brain, text: str = "hi") -> list:
    """All events of one reply."""
    return [e async for e in brain.respond(text, 1)]


async def test_streams_a_reply(server):
    """A healthy server streams the reply in many deltas, with the schema as response_format."""
    backend = _backend(server, "ok")
    deltas = [d async for d in backend.stream([{"role": "user", "content": "hi"}], reply_schema(PROFILE), 60)]
    assert len(deltas) > 3 and json.loads("".join(deltas))["Sentiment"] == "happy"
    sent = server.requests[-1]
    assert sent["body"]["response_format"]["type"] == "json_schema" and sent["body"]["stream"] is True
    assert {k.lower(): v for k, v in sent["headers"].items()}["authorization"] == f"Bearer {KEY}"


async def test_500_is_retried_then_fails(server):
    """A server that keeps failing is tried 1 + max_retries times, then reported as transient."""
    before = server.count("fail500")
    with pytest.raises(BackendError) as caught:
        await _text(_backend(server, "fail500", max_retries=1))
    assert caught.value.transient and "500" in str(caught.value)
    assert server.count("fail500") - before == 2


async def test_flaky_500_recovers(server):
    """One 500 then success: the retry answers."""
    assert "Hello from the test server" in await _text(_backend(server, "flaky"))
    assert server.count("flaky") == 2


async def test_429_honours_retry_after(server):
    """A 429 with Retry-After: 1 waits about that long before retrying."""
    started = time.monotonic()
    assert "Hello" in await _text(_backend(server, "rate429"))
    assert time.monotonic() - started >= 0.9
    assert server.count("rate429") == 2


async def test_long_retry_after_is_not_waited_for(server):
    """A Retry-After longer than is worth waiting fails at once, so the fallback can answer."""
    with pytest.raises(BackendError, match="429"):
        await _text(_backend(server, "rate429long"))
    assert server.count("rate429long") == 1


async def test_stall_mid_stream_finishes_what_was_said(server):
    """A stream that goes silent after a sentence: that sentence is the reply, and an error says why."""
    brain = Brain(PROFILE, [_backend(server, "stall", stall_timeout_s=0.5), ScriptedBackend().say("{}")])
    events = await _events(brain)
    done = events[-1]
    assert isinstance(done, ReplyDone) and done.text == "The first sentence arrived fine."
    assert done.model.startswith("openai:stall")
    assert any(isinstance(e, StageError) and "timed out" in e.message for e in events)


async def test_malformed_sse_falls_back(server):
    """Events that are not JSON fail the backend, and the next one answers."""
    local = ScriptedBackend(name="local").say(json.dumps({"Sentiment": "greeting", "Response": "Hi!"}))
    events = await _events(Brain(PROFILE, [_backend(server, "badsse"), local]))
    errors = [e.message for e in events if isinstance(e, StageError)]
    assert errors and "malformed" in errors[0]
    assert events[-1].model == "local"


async def test_401_names_the_variable_not_the_key(server):
    """A refused key: one line naming the variable; the key (echoed by the server) never shows."""
    local = ScriptedBackend(name="local").say(json.dumps({"Sentiment": "greeting", "Response": "Hi!"}))
    events = await _events(Brain(PROFILE, [_backend(server, "auth401"), local]))
    error = next(e for e in events if isinstance(e, StageError))
    assert "401" in error.message and KEY_ENV in error.message
    assert server.count("auth401") == 1
    assert not any(KEY in json.dumps(e.to_dict()) for e in events)


async def test_404_names_the_model(server):
    """A wrong model name says which model and where."""
    with pytest.raises(BackendError) as caught:
        await _text(_backend(server, "notfound"))
    assert "404" in str(caught.value) and "'notfound'" in str(caught.value) and "127.0.0.1" in str(caught.value)
    assert not caught.value.transient


async def test_unsupported_schema_downgrades_to_json_object(server):
    """A 400 about json_schema retries with json_object, and remembers it."""
    backend = _backend(server, "noschema")
    assert "Hello" in await _text(backend)
    formats = [(r["body"].get("response_format") or {}).get("type")
               for r in server.requests if r["body"]["model"] == "noschema"]
    assert formats == ["json_schema", "json_object"] and backend.format == "json_object"


async def test_missing_key_is_one_line_and_sends_nothing(server, monkeypatch):
    """No key: the error names the variable to set, and no request goes out."""
    monkeypatch.delenv(KEY_ENV)
    before = len(server.requests)
    with pytest.raises(BackendError, match=KEY_ENV):
        await _text(_backend(server, "ok"))
    assert len(server.requests) == before


async def test_local_server_needs_no_key(server, monkeypatch):
    """Ollama-style servers run without a key."""
    monkeypatch.delenv(KEY_ENV)
    assert "Hello" in await _text(_backend(server, "ok", key_required=False))


async def test_azure_uses_deployment_path_version_and_api_key_header(server):
    """Azure OpenAI: the deployment in the path, api-version in the query, the key in api-key."""
    backend = _backend(server, "ok", base_url="", azure_endpoint=server.url.removesuffix("/v1"),
                       azure_api_version="2024-10-21")
    assert backend.name == "azure:ok"
    assert "Hello" in await _text(backend)
    sent = server.requests[-1]
    assert "/openai/deployments/ok/chat/completions" in sent["path"] and "api-version=2024-10-21" in sent["path"]
    assert sent["headers"].get("api-key") == KEY


async def test_fallback_chain_from_config_reaches_the_embedded_model(server):
    """model = a broken server, fallback = ["embedded"]: the robot still answers, from the local model."""
    config = Config(brain=BrainConfig(model=f"{server.url}|fail500", fallback=("embedded",), max_retries=0, timeout_s=120.0,
                                      api_key_env=KEY_ENV, seed=3))
    brain = make_brain(config, PROFILE)
    events = await _events(brain, "Hello!")
    assert any(isinstance(e, StageError) and "500" in e.message for e in events)
    assert events[-1].model.startswith("embedded:") and events[-1].text.strip()


def test_model_specs():
    """Each model form maps to the right endpoint; a bad one names the key and the forms."""
    brain = BrainConfig()
    assert remote_settings(brain, "openai:gpt-4o").key_required
    assert remote_settings(brain, "ollama:llama3.2").base_url == "http://localhost:11434/v1"
    local = remote_settings(brain, "http://127.0.0.1:8080/v1|qwen")
    assert (local.base_url, local.model, local.key_required) == ("http://127.0.0.1:8080/v1", "qwen", False)
    with pytest.raises(ConfigError, match="brain.model"):
        remote_settings(brain, "gpt4")
    with pytest.raises(ConfigError, match="azure_endpoint"):
        remote_settings(BrainConfig(), "azure:gpt-4o")


async def test_key_not_in_debug_logs(server, caplog):
    """Even the SDK's debug logging of a failing request never shows the key."""
    caplog.set_level("DEBUG")
    with contextlib.suppress(BackendError):
        await _text(_backend(server, "auth401"))
    with contextlib.suppress(BackendError):
        await _text(_backend(server, "fail500", max_retries=0))
    assert caplog.records and KEY not in caplog.text


async def test_connection_refused_is_retried_then_reported():
    """Nothing listening: retried as transient, then one line saying where it could not connect."""
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    backend = RemoteBackend(RemoteSettings(model="m", key_env=KEY_ENV, base_url=f"http://127.0.0.1:{port}/v1",
                                           max_retries=1, connect_timeout_s=2.0))
    with pytest.raises(BackendError) as caught:
        await _text(backend)
    assert caught.value.transient and f"cannot connect to 127.0.0.1:{port}" in str(caught.value)
