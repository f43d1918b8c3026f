"""Sentiment cues: the grammar offers a small model only the sentiments the person's words support."""

from __future__ import annotations

import json

import pytest

from botson.brain.brain import Brain
from botson.brain.scripted import ScriptedBackend
from botson.brain.sentiment_cues import open_sentiments
from botson.events import ReplyDone
from botson.profile import load_profile

BOTSON = load_profile("botson")


@pytest.mark.parametrize(("said", "open_"), [
    ("Hiya, nice to see you.", ["greeting"]),
    ("Good evening! My cat died yesterday.", ["greeting", "sad"]),
    ("Right, I have to go now, see you tomorrow.", ["greeting"]),
    ("Show me your best dance moves!", ["dance"]),
    ("My grandad is in hospital and I'm worried.", ["happy", "sad", "serious"]),
    ("We bought a new sofa.", ["happy", "serious"]),
    ("What is the tallest tree in the world?", ["happy", "serious"]),
])
def test_the_words_leave_open_only_the_sentiments_they_support(said, open_):
    """A greeting opens only greeting (sad news too), dancing only dance, 'sad' needs a word of loss or worry."""
    assert open_sentiments(said, BOTSON) == open_


async def test_the_small_model_profile_sends_the_narrowed_enum_and_paper_the_whole_one():
    """botson (sentiment_cues = true) narrows each request's Sentiment enum; paper keeps all five."""
    reply = json.dumps({"Sentiment": "greeting", "Response": "Hello!"})
    for profile, expected in ((BOTSON, ["greeting"]), (load_profile("paper"), load_profile("paper").sentiment_names)):
        backend = ScriptedBackend().say(reply)
        brain = Brain(profile, [backend], reply_format="json")  # the tagged form's grammar: test_tagged_reply
        async for _ in brain.respond("Hello there, robot.", 1):
            pass
        schema = backend.schemas[0]
        assert schema is not None and schema["properties"]["Sentiment"]["enum"] == expected
        assert brain.schema["properties"]["Sentiment"]["enum"] == profile.sentiment_names  # the base is unchanged


async def test_the_embedded_model_greets_a_greeting(embedded):
    """SmolLM2 under the narrowed grammar: a hello is a greeting (it said 'happy' to most hellos before)."""
    brain = Brain(BOTSON, [embedded])
    done = [e async for e in brain.respond("Good morning. I'm Helen.", 1) if isinstance(e, ReplyDone)][-1]
    assert done.sentiment == "greeting" and done.model.startswith("embedded")
