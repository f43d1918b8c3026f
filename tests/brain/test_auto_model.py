"""brain.model = "auto" against a real llama.cpp server on loopback, and a server that lists models but fails chat."""

from __future__ import annotations

import dataclasses
import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from botson.brain.discover import (
    chosen_spec,
    describe,
    discover,
    list_models,
    rank_key,
    size_billions,
)
from botson.brain.factory import make_backends
from botson.brain.remote import RemoteBackend
from botson.config import BrainConfig


class _ListsButFails(BaseHTTPRequestHandler):
    """Lists a large chat model and an embedding model; every chat request is a 500."""

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        body = json.dumps({"object": "list", "data": [{"id": "big-chat-70b-instruct"},
                                                      {"id": "nomic-embed-text"}]}).encode()
        self.send_response(200 if self.path == "/v1/models" else 404)
        self.send_header("Content-Type", "application/json")
        self.end_headers()
        self.wfile.write(body)

    def do_POST(self) -> None:  # noqa: N802 - http.server's name
        self.send_response(500)
        self.end_headers()

    def log_message(self, *args: object) -> None:
        """Quiet."""


@pytest.fixture(scope="module")
def failing_url():
    """A loopback server (port 0) that lists models but fails on chat."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), _ListsButFails)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/v1"
    server.shutdown()
    server.server_close()


def test_names_rank_by_size_then_instruction_tuning():
    """'llama3.1:70b' beats '8b' beats 'SmolLM2-135M'; an instruct model beats its base model."""
    assert size_billions("llama3.1:8b") == 8 and size_billions("SmolLM2-135M-Instruct") == 0.135
    names = ["SmolLM2-135M-Instruct", "llama3.1:70b", "qwen2.5:7b-instruct", "qwen2.5:7b"]
    assert sorted(names, key=rank_key, reverse=True) == ["llama3.1:70b", "qwen2.5:7b-instruct", "qwen2.5:7b",
                                                          "SmolLM2-135M-Instruct"]


def test_nothing_listening_means_the_embedded_model(unused_tcp_port_url):
    """No server answers: auto chooses the embedded model and says so."""
    found = discover((unused_tcp_port_url,), chat_timeout_s=5)
    assert found == [] and chosen_spec(found) == "embedded"
    assert "using the embedded model" in describe(found)[0]


def test_the_llama_server_is_chosen_over_one_that_fails_on_chat(llama_url, failing_url):
    """The bigger model lists first but fails chat: skipped with its reason; the llama.cpp one is chosen."""
    assert list_models(llama_url)
    found = discover((failing_url, llama_url), chat_timeout_s=120)
    lines = describe(found)
    assert found[0].model == "big-chat-70b-instruct" and not found[0].usable
    assert "skipped (chat failed with HTTP 500)" in lines[0]
    assert all("nomic-embed" not in line for line in lines)
    print("\n".join(lines))  # for the closing note: what auto found and chose
    chosen = next(c for c in found if c.usable)
    assert chosen.base_url == llama_url and chosen_spec(found) == f"{llama_url}|{chosen.model}"


def test_auto_builds_the_found_model_then_the_embedded_one(llama_url, capsys):
    """make_backends: the local server's model first, the embedded model last; stderr says what was chosen."""
    brain = dataclasses.replace(BrainConfig(), model="auto", fallback=(), auto_servers=(llama_url,), timeout_s=120)
    backends = make_backends(brain)
    assert isinstance(backends[0], RemoteBackend) and backends[0].settings.base_url == llama_url
    assert backends[-1].name.startswith("embedded")
    said = capsys.readouterr().err
    assert f"brain.model = auto: {backends[0].settings.model} at {llama_url}: chosen" in said
    for backend in backends:
        backend.close()


@pytest.fixture
def unused_tcp_port_url():
    """A loopback URL where nothing listens (a port bound then released)."""
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    return f"http://127.0.0.1:{port}/v1"
