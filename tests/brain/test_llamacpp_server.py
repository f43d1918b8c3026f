"""The OpenAI-compatible backend against a real llama.cpp HTTP server on loopback, through the openai SDK."""

from __future__ import annotations

import json

from botson.brain.brain import Brain, reply_schema
from botson.brain.remote import RemoteBackend, RemoteSettings
from botson.events import FirstToken, ReplyDone, ReplySentence, SentimentKnown
from botson.profile import load_profile

PROFILE = load_profile("botson")


def _backend(url: str) -> RemoteBackend:
    """A keyless backend for the local server (as for Ollama, LM Studio, vLLM)."""
    return RemoteBackend(RemoteSettings(model="smollm2", key_env="BOTSON_NO_SUCH_KEY", base_url=url,
                                        key_required=False, context_tokens=2048, temperature=0.2,
                                        stall_timeout_s=60.0))


async def test_streams_schema_valid_json(llama_url):
    """The SDK streams the reply in several deltas; json_schema constrains it, Sentiment first."""
    backend = _backend(llama_url)
    deltas = [d async for d in backend.stream([{"role": "user", "content": "Hello!"}], reply_schema(PROFILE), 60)]
    assert len(deltas) > 3
    data = json.loads("".join(deltas))
    assert list(data) == ["Sentiment", "Response"] and data["Sentiment"] in PROFILE.sentiment_names
    assert backend.format == "json_schema"


async def test_brain_turn_through_the_server(llama_url):
    """A whole turn over HTTP gives the brain's event sequence."""
    brain = Brain(PROFILE, [_backend(llama_url)], reply_timeout_s=120)
    events = [e async for e in brain.respond("Can you help me with my crossword?", 1)]
    kinds = [type(e) for e in events]
    assert kinds[0] is FirstToken and kinds[-1] is ReplyDone
    assert SentimentKnown in kinds and ReplySentence in kinds
    done = events[-1]
    assert isinstance(done, ReplyDone) and done.model.startswith("openai:smollm2@127.0.0.1:")
