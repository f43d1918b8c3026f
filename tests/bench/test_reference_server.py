"""The reference cloud model speaks OpenAI chat completions: the openai SDK reads it, streamed or not."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from typing import Any

import httpx
import openai
import pytest

from botson.bench.reference_server import ReferenceServer

HELLO: Any = [{"role": "system", "content": "You are Botson."}, {"role": "user", "content": "Hello Botson!"}]


@pytest.fixture
def server() -> Iterator[ReferenceServer]:
    """A reference server a little faster than the default, so tests stay short."""
    with ReferenceServer(ttft_ms=300, tokens_per_s=100) as running:
        yield running


def _client(server: ReferenceServer) -> Any:
    """An OpenAI SDK client pointed at the server."""
    return openai.OpenAI(base_url=server.base_url, api_key="test", max_retries=0, timeout=30)


def test_stream_is_read_by_the_openai_sdk(server: ReferenceServer) -> None:
    chunks = list(_client(server).chat.completions.create(model="m", messages=HELLO, stream=True))
    text = "".join(c.choices[0].delta.content or "" for c in chunks if c.choices)
    reply = json.loads(text)
    assert list(reply) == ["Sentiment", "Response"], "Sentiment comes first so the gesture starts early"
    assert reply["Sentiment"] == "greeting"
    assert chunks[-1].choices[0].finish_reason == "stop"
    assert all(len(c.choices[0].delta.content or "") <= 4 for c in chunks if c.choices)


def test_non_stream_reply_is_one_completion(server: ReferenceServer) -> None:
    done = _client(server).chat.completions.create(
        model="m", messages=[{"role": "user", "content": "Can you dance for me?"}])
    assert done.object == "chat.completion"
    assert json.loads(done.choices[0].message.content or "")["Sentiment"] == "dance"
    assert done.usage is not None and done.usage.completion_tokens > 5


def test_raw_stream_is_valid_sse_ending_in_done(server: ReferenceServer) -> None:
    body = {"model": "m", "messages": HELLO, "stream": True, "stream_options": {"include_usage": True}}
    with httpx.stream("POST", f"{server.base_url}/chat/completions", json=body, timeout=30) as response:
        assert response.headers["content-type"].startswith("text/event-stream")
        lines = [line for line in response.iter_lines() if line]
    assert all(line.startswith("data: ") for line in lines)
    assert lines[-1] == "data: [DONE]"
    payloads = [json.loads(line[6:]) for line in lines[:-1]]
    assert {p["object"] for p in payloads} == {"chat.completion.chunk"}
    assert payloads[-1]["usage"]["completion_tokens"] == sum(
        1 for p in payloads if p["choices"] and p["choices"][0]["delta"].get("content"))


def test_time_to_first_token_and_rate_are_roughly_honoured() -> None:
    with ReferenceServer(ttft_ms=400, tokens_per_s=50) as server:
        start = time.monotonic()
        arrivals = [time.monotonic() - start for c in _client(server).chat.completions.create(
            model="m", messages=HELLO, stream=True) if c.choices and c.choices[0].delta.content]
    assert arrivals[0] >= 0.3, "the first token waits for the time to first token"
    assert arrivals[-1] - arrivals[0] >= 0.8 * (len(arrivals) - 1) / 50, "tokens come no faster than the rate"
    assert arrivals[0] < 10.0, "generous bound: the server answers at all"


def test_max_tokens_cuts_the_reply(server: ReferenceServer) -> None:
    done = _client(server).chat.completions.create(model="m", messages=HELLO, max_tokens=3)
    assert len(done.choices[0].message.content or "") <= 12
    assert server.requests[-1]["max_tokens"] == 3
    assert done.choices[0].finish_reason == "length", "a reply max_tokens cut says so, as OpenAI's do"


def test_a_server_token_cap_cuts_every_reply_and_says_length() -> None:
    with ReferenceServer(ttft_ms=0, tokens_per_s=2000, reply_tokens_max=5) as server:
        chunks = list(_client(server).chat.completions.create(model="m", messages=HELLO, stream=True))
    text = "".join(c.choices[0].delta.content or "" for c in chunks if c.choices)
    assert len(text) <= 20 and chunks[-1].choices[0].finish_reason == "length"
    with pytest.raises(ValueError, match="reply_tokens_max >= 0"):
        ReferenceServer(reply_tokens_max=-1)


def test_unknown_route_is_404(server: ReferenceServer) -> None:
    response = httpx.post(f"{server.base_url}/completions", json={}, timeout=10)
    assert response.status_code == 404
    assert httpx.get(f"{server.base_url}/models", timeout=10).json()["data"][0]["id"]
