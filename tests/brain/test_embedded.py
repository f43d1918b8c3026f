"""The offline default on the real model: SmolLM2-135M through llama.cpp, schema-constrained."""

from __future__ import annotations

import asyncio
import json

from botson.brain.brain import Brain, reply_schema
from botson.events import FirstToken, ReplyDone, ReplySentence, SentimentKnown
from botson.profile import load_profile


async def test_reply_is_schema_valid_json_with_sentiment_first(embedded):
    """Constrained decoding gives JSON with the Sentiment field first and a known sentiment."""
    profile = load_profile("botson")
    raw = "".join([d async for d in embedded.stream(
        [{"role": "user", "content": "Hello!"}], reply_schema(profile), 80)])
    data = json.loads(raw)
    assert list(data)[0] == "Sentiment" and data["Sentiment"] in profile.sentiment_names


async def test_brain_streams_events_from_the_model(embedded):
    """A real turn gives the full event sequence, the sentiment before the first sentence."""
    brain = Brain(load_profile("botson"), [embedded])
    events = [e async for e in brain.respond("I passed my driving test today!", 1)]
    kinds = [type(e) for e in events]
    assert kinds[0] is FirstToken and kinds[-1] is ReplyDone
    assert kinds.index(SentimentKnown) < kinds.index(ReplySentence)
    done = events[-1]
    assert isinstance(done, ReplyDone)
    assert done.text.strip() and done.sentiment in brain.profile.sentiment_names


async def test_closing_a_stream_stops_generation(embedded):
    """Leaving a reply early frees the model for the next request at once."""
    stream = embedded.stream([{"role": "user", "content": "Tell me a very long story."}], None, 400)
    first = await anext(stream)
    await stream.aclose()
    rest = await asyncio.wait_for(_collect(embedded), timeout=60)
    assert first and rest


async def _collect(embedded) -> str:
    """One short reply."""
    return "".join([d async for d in embedded.stream([{"role": "user", "content": "Hi"}], None, 8)])
