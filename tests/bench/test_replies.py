"""The reference model's reply table and tokenizer."""

from __future__ import annotations

import json

from hypothesis import given
from hypothesis import strategies as st

from botson.bench.replies import asked_format, choose_reply, reply_json, reply_text, tokenize
from botson.bench.utterances import BENCH_UTTERANCES
from botson.brain.tagged import format_line
from botson.profile import load_profile


def test_words_pick_the_sentiment() -> None:
    assert choose_reply("Hello Botson, my name is Sam")[0] == "greeting"
    assert choose_reply("thank you so much")[0] == "happy"
    assert choose_reply("my dog died yesterday")[0] == "sad"
    assert choose_reply("can you do a dance")[0] == "dance"
    assert choose_reply("help with my crossword, a five letter word")[0] == "serious"
    assert choose_reply("this is about nothing in particular")[0] == "serious"


def test_every_bench_utterance_gets_a_profile_sentiment() -> None:
    names = set(load_profile("botson").sentiment_names)
    found = {json.loads(reply_json(text))["Sentiment"] for text in BENCH_UTTERANCES}
    assert found <= names
    assert len(found) == len(names), "the bench exercises every gesture"


def test_this_is_not_mistaken_for_hi() -> None:
    assert choose_reply("this thing")[0] != "greeting"


@given(st.text(max_size=300))
def test_tokens_join_back_to_the_text(text: str) -> None:
    tokens = tokenize(text)
    assert "".join(tokens) == text
    assert all(1 <= len(t) <= 4 for t in tokens)


def test_the_form_is_read_from_the_request_never_fixed() -> None:
    """response_format: JSON; else the last example or history reply's form; else the system prompt's words."""
    system = {"role": "system", "content": "You are Botson. " + format_line(["happy", "sad"])}
    tagged = {"role": "assistant", "content": "sad|Oh no."}
    as_json = {"role": "assistant", "content": '{"Sentiment":"sad","Response":"Oh no."}'}
    assert asked_format({"messages": [system]}) == "tagged"
    assert asked_format({"messages": [{"role": "system", "content": "You are Botson."}]}) == "json"
    assert asked_format({"messages": [system, as_json]}) == "json"
    assert asked_format({"messages": [{"role": "system", "content": "Hi."}, tagged]}) == "tagged"
    assert asked_format({"messages": [system, tagged], "response_format": {"type": "json_object"}}) == "json"
    assert reply_text("my cat is sick", "tagged") == "sad|" + json.loads(reply_json("my cat is sick"))["Response"]
