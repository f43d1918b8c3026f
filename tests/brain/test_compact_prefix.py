"""The model sees its replies compact ({"Sentiment":"happy","Response":"...}): fewer tokens before the first
spoken word, the same two fields of the paper's single inference, and every reader still accepts both forms."""

from __future__ import annotations

import json

from botson.brain.brain import Brain
from botson.brain.parse import parse_reply
from botson.brain.prompt import compact_reply, prompt_messages, split_preprompt
from botson.brain.scripted import ScriptedBackend
from botson.brain.stream import ReplyStream, StreamedSentence, StreamedSentiment
from botson.profile import load_profile

BOTSON = load_profile("botson")


def test_the_example_replies_are_sent_compact_with_the_same_fields() -> None:
    _system, pairs = split_preprompt(BOTSON.preprompt)
    sent = [m["content"] for m in prompt_messages(BOTSON.preprompt) if m["role"] == "assistant"]
    assert len(sent) == len(pairs) > 5
    for (_user, written), compact in zip(pairs, sent, strict=True):
        assert json.loads(compact) == json.loads(written)
        assert '": ' not in compact and '", "' not in compact
        assert list(json.loads(compact))[0] == "Sentiment"  # still first: the gesture starts before the voice


def test_text_that_is_not_a_json_object_is_left_as_written() -> None:
    for text in ("Hello there!", '["a", "b"]', '{"Sentiment": "happy", '):
        assert compact_reply(text) == text


async def test_the_history_keeps_a_spaced_reply_compact() -> None:
    spaced = json.dumps({"Sentiment": "happy", "Response": "That is great news! Tell me more."})
    brain = Brain(BOTSON, [ScriptedBackend().say(spaced)])
    _ = [event async for event in brain.respond("I won a prize", 1)]
    stored = brain.history.exchanges[-1][1]["content"]
    assert stored == '{"Sentiment":"happy","Response":"That is great news! Tell me more."}'


def test_a_compact_reply_streams_and_parses_like_a_spaced_one() -> None:
    for raw in ('{"Sentiment":"sad","Response":"I am so sorry. Do you want to talk?"}',
                '{"Sentiment": "sad", "Response": "I am so sorry. Do you want to talk?"}'):
        reader = ReplyStream(BOTSON)
        items = [item for start in range(0, len(raw), 4) for item in reader.feed(raw[start:start + 4])]
        items += reader.finish()
        assert isinstance(items[0], StreamedSentiment) and items[0].name == "sad"
        assert [i.text for i in items if isinstance(i, StreamedSentence)] == ["I am so sorry.", "Do you want to talk?"]
        parsed = parse_reply(raw, BOTSON)
        assert parsed.sentiment == "sad" and not parsed.repaired and parsed.response == "I am so sorry. Do you want to talk?"
