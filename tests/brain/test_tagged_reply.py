"""The tagged reply form (`sad|Oh no.`): the sentiment first, then the text, read through Brain.respond as a
real reply is; JSON where the profile cannot carry it, and every reader still accepts what a model writes."""

from __future__ import annotations

import json
from typing import Any

import pytest

from botson.bench.reference_server import ReferenceServer
from botson.bench.replies import reply_text, tokenize
from botson.bench.utterances import BENCH_UTTERANCES
from botson.brain.brain import Brain
from botson.brain.parse import is_clean_reply, parse_reply
from botson.brain.remote import RemoteBackend, RemoteSettings
from botson.brain.scripted import ScriptedBackend
from botson.brain.stream import ReplyStream, StreamedSentence, StreamedSentiment
from botson.brain.tagged import as_tagged, read_tag
from botson.config import load_config
from botson.errors import ConfigError
from botson.events import Event, ReplyDone, ReplySentence, SentimentKnown
from botson.profile import load_profile

BOTSON = load_profile("botson")


async def _turn(brain: Brain, text: str, turn: int = 1) -> list[Event]:
    """The events of one reply."""
    return [event async for event in brain.respond(text, turn)]


def _said(events: list[Event]) -> list[str]:
    """The sentences handed to the voice."""
    return [e.text for e in events if isinstance(e, ReplySentence)]


def _gesture_first(events: list[Event]) -> bool:
    """True when the sentiment (the gesture) comes before the first sentence."""
    kinds = [type(e) for e in events]
    return kinds.index(SentimentKnown) < kinds.index(ReplySentence)


async def test_a_tagged_reply_streams_its_sentiment_then_its_sentences() -> None:
    model = ScriptedBackend("openai:gpt-4o", chunk_chars=2).say("sad|Oh no, I'm sorry. That is a bad start")
    events = await _turn(Brain(BOTSON, [model], reply_format="tagged"), "My phone broke this morning.")
    assert _gesture_first(events)
    assert next(e for e in events if isinstance(e, SentimentKnown)).sentiment == "sad"
    assert _said(events) == ["Oh no,", "I'm sorry. That is a bad start"], "the end of the stream ends the text"
    done = events[-1]
    assert isinstance(done, ReplyDone) and done.repaired == [] and done.sentiment == "sad"


@pytest.mark.parametrize("raw", ["sad|Oh no, I am sorry to hear it. That is a bad start to",
                                 '{"Sentiment":"sad","Response":"Oh no, I am sorry to hear it. That is a bad start to'])
async def test_a_reply_cut_at_max_tokens_drops_its_unfinished_sentence_in_either_form(raw: str) -> None:
    """finish_reason 'length': the tagged form has no closing mark, so the model's word is what tells it was cut."""
    model = ScriptedBackend("openai:gpt-4o", chunk_chars=3).say(raw, finish_reason="length")
    brain = Brain(BOTSON, [model], reply_format="tagged")
    events = await _turn(brain, "My phone broke this morning.")
    assert _said(events) == ["Oh no,", "I am sorry to hear it."]
    done = events[-1]
    assert isinstance(done, ReplyDone) and "unfinished sentence dropped" in done.repaired and done.sentiment == "sad"
    stored = json.loads(brain.history.exchanges[-1][1]["content"])
    assert stored == {"Sentiment": "sad", "Response": "Oh no, I am sorry to hear it."}, "the history: what was said"


async def test_a_reference_server_reply_cut_by_its_token_cap_ends_on_a_whole_sentence() -> None:
    """Through the OpenAI SDK: the server cuts every reply at 18 tokens and says finish_reason 'length'."""
    with ReferenceServer(ttft_ms=0, tokens_per_s=2000, reply_tokens_max=18) as server:
        settings = RemoteSettings(model="botson-reference", key_env="UNSET_KEY", base_url=server.base_url,
                                  key_required=False)
        said = {}
        for reply_format in ("tagged", "json"):
            backend = RemoteBackend(settings)
            events = await _turn(Brain(BOTSON, [backend], reply_format=reply_format),
                                 "My cat was sick this week and I feel sad.")
            done = events[-1]
            assert isinstance(done, ReplyDone) and "unfinished sentence dropped" in done.repaired
            assert backend.finish_reason == "length"
            said[reply_format] = _said(events)
    assert said == {"tagged": ["I am so sorry to hear that.", "That sounds really hard."],  # not "Do you want to ta"
                    "json": ["I am so sorry to hear that."]}


async def test_the_request_asks_for_the_form_and_the_history_goes_back_in_it() -> None:
    model = ScriptedBackend("openai:gpt-4o").say("greeting|Hello Sam!").say("happy|Well done!")
    brain = Brain(BOTSON, [model], reply_format="tagged")
    await _turn(brain, "Hi, I'm Sam.", 1)
    await _turn(brain, "I won the race.", 2)
    request = model.requests[1]
    assert model.schemas == [None, None], "no JSON schema: the model writes the tagged form"
    assert "then |, then what you say" in request[0]["content"]
    replies = [m["content"] for m in request if m["role"] == "assistant"]
    assert replies[0] == "dance|Watch this, here come my best robot moves!", "the example turns, converted"
    assert replies[-1] == "greeting|Hello Sam!", "the history, sent back in the same form"
    stored = brain.history.exchanges[-1][1]["content"]
    assert json.loads(stored) == {"Sentiment": "happy", "Response": "Well done!"}, "the history itself stays JSON"


@pytest.mark.parametrize(("raw", "sentiment", "text"), [
    ('{"Sentiment":"happy","Response":"Great news! Well done."}', "happy", "Great news! Well done."),
    ("```\nserious|Let me think.\n```", "serious", "Let me think."),
    ("cheerful|Hooray for you!", "happy", "Hooray for you!"),
    ("banana|It is yellow.", "serious", "It is yellow."),
    ("Hello there, it is nice to meet you.", "serious", "Hello there, it is nice to meet you."),
    ('dance|{"Response": "Watch me go!", "Sentiment": "dance"}', "dance", "Watch me go!"),
    ("sad|", "sad", "Sorry, I didn't catch that. Could you say it again?"),
])
async def test_whatever_a_tagged_model_writes_is_spoken_and_gestured(raw: str, sentiment: str, text: str) -> None:
    """JSON anyway, a fence, a synonym or an unknown tag, no tag at all, JSON after the tag, nothing after it."""
    events = await _turn(Brain(BOTSON, [ScriptedBackend("openai:gpt-4o").say(raw)], reply_format="tagged"),
                         "Tell me something.")
    assert _gesture_first(events)
    done = events[-1]
    assert isinstance(done, ReplyDone) and done.sentiment == sentiment and done.text == text


def test_the_stream_gives_the_sentiment_at_the_bar_in_any_chunking() -> None:
    raw = "  serious | Let me think. A five letter word for happy could be merry."
    for size in (1, 3, 4, 7):
        reader = ReplyStream(BOTSON)
        items: list[Any] = []
        for start in range(0, len(raw), size):
            items += reader.feed(raw[start:start + size])
            if start + size < raw.index("|"):
                assert not items, "nothing is known before the bar"
        items += reader.finish()
        assert items[0] == StreamedSentiment("serious")
        assert [i.text for i in items if isinstance(i, StreamedSentence)] == [
            "Let me think.", "A five letter word for happy could be merry."]
    parsed = parse_reply(raw, BOTSON)
    assert (parsed.sentiment, parsed.repaired) == ("serious", [])


def test_a_reply_that_starts_otherwise_is_read_as_before() -> None:
    assert read_tag("Oh no|") == read_tag("{") == read_tag("sad") is None
    assert read_tag("Oh, no | that") is None, "a tag is one word at the very start"
    assert as_tagged('{"Sentiment":"sad","Response":"I am sorry."}') == "sad|I am sorry."
    assert as_tagged('{"Sentiment":"sad","Response":"x","Gesture":"nod"}').startswith("{"), "only the two fields"
    assert is_clean_reply("sad|I am sorry.", BOTSON, "tagged")
    assert not is_clean_reply("sadness|I am sorry.", BOTSON, "tagged")
    assert not is_clean_reply('{"Sentiment":"sad","Response":"x"}', BOTSON, "tagged")


async def test_profiles_the_form_cannot_carry_keep_json() -> None:
    """The paper's profile (no example turns: the paper's JSON exactly) and a Gesture field."""
    for name in ("paper", "expressive"):
        profile = load_profile(name)
        model = ScriptedBackend("openai:gpt-4o").say(json.dumps({"Sentiment": "happy", "Response": "Hi!"}))
        brain = Brain(profile, [model], reply_format="tagged")
        await _turn(brain, "Hello!")
        assert brain.reply_format_for(model) == "json"
        assert model.schemas[0] == brain.schema and model.requests[0][0]["content"] == brain.prompt[0]["content"]


async def test_json_stays_a_choice_and_a_wrong_value_is_one_line(tmp_path: Any) -> None:
    model = ScriptedBackend("openai:gpt-4o").say('{"Sentiment":"sad","Response":"Oh no."}')
    events = await _turn(Brain(BOTSON, [model], reply_format="json"), "My phone broke.")
    assert model.schemas[0] is not None and _said(events) == ["Oh no."]
    with pytest.raises(ValueError, match="allowed values are auto, json, tagged"):
        Brain(BOTSON, [model], reply_format="yaml")
    path = tmp_path / "botson.toml"
    path.write_text('[brain]\nreply_format = "yaml"\n')
    with pytest.raises(ConfigError, match=r"brain.reply_format = 'yaml': allowed values are auto, json, tagged$") as err:
        load_config(str(path))
    assert "\n" not in str(err.value)


async def test_auto_asks_a_cloud_model_tagged_and_its_embedded_fallback_json() -> None:
    """One conversation, two forms: the cloud model fails before a word, the fallback answers in JSON."""
    cloud = ScriptedBackend("openai:gpt-4o").fail("503", transient=False)
    local = ScriptedBackend("embedded:SmolLM2", accepts_grammar=True).say('{"Sentiment":"sad","Response":"Oh no."}')
    brain = Brain(BOTSON, [cloud, local])
    events = await _turn(brain, "My phone broke.")
    assert [brain.reply_format_for(b) for b in (cloud, local)] == ["tagged", "json"]
    assert cloud.schemas == [None] and local.schemas[0] is not None and local.grammars == [""]
    assert _gesture_first(events) and _said(events) == ["Oh no."]
    assert local.requests[0][2]["content"].startswith('{"Sentiment":"dance"'), "the examples stay JSON for it"


def test_auto_keeps_a_small_server_model_on_its_json_schema() -> None:
    """A small model behind Ollama is as small as the embedded one: JSON, the schema holding it."""
    brain = Brain(BOTSON, [ScriptedBackend("embedded:SmolLM2")])
    names = ("ollama:qwen2.5:0.5b", "ollama:llama3.2:1b", "ollama:llama3.1:8b", "azure:gpt-4o", "embedded:SmolLM2")
    assert [brain.reply_format_for(ScriptedBackend(n)) for n in names] == ["json", "json", "tagged", "tagged", "json"]


async def test_a_grammar_holds_the_in_process_model_to_the_open_sentiments() -> None:
    model = ScriptedBackend("embedded:SmolLM2", accepts_grammar=True).say("greeting|Hello Sam!")
    events = await _turn(Brain(BOTSON, [model], reply_format="tagged"), "Hi, I'm Sam.")
    assert model.schemas == [None]
    assert model.grammars[0].startswith('root ::= ("greeting") "|"'), "sentiment_cues: a greeting is a greeting"
    assert _said(events) == ["Hello Sam!"]


async def test_the_reference_model_answers_in_the_form_the_request_asks() -> None:
    """Through the OpenAI SDK: tagged for the botson profile's tagged request, JSON under a response_format."""
    with ReferenceServer(ttft_ms=0, tokens_per_s=2000) as server:
        settings = RemoteSettings(model="botson-reference", key_env="UNSET_KEY", base_url=server.base_url,
                                  key_required=False)
        raws = []
        for profile, reply_format in ((BOTSON, "tagged"), (BOTSON, "json"), (load_profile("paper"), "auto")):
            events = await _turn(Brain(profile, [RemoteBackend(settings)], reply_format=reply_format),
                                 "My cat was sick this week and I feel sad.")
            done = events[-1]
            assert isinstance(done, ReplyDone) and done.sentiment == "sad" and _gesture_first(events)
            assert done.text == "I am so sorry to hear that. That sounds really hard. Do you want to talk about it?"
            raws.append(done.raw)
    assert raws[0] == "sad|" + raws[2].split('"Response": "')[1][:-2]
    assert json.loads(raws[1]) == json.loads(raws[2])
    assert "response_format" not in server.requests[0] and "response_format" in server.requests[1]


async def test_llama_cpp_follows_the_tagged_grammar(embedded: Any) -> None:
    """SmolLM2 through xllamacpp: the request's `grammar` holds it to `sentiment|text`, one line."""
    brain = Brain(BOTSON, [embedded], reply_format="tagged")
    events = await _turn(brain, "My uncle is in hospital.")
    done = events[-1]
    assert isinstance(done, ReplyDone) and done.model.startswith("embedded") and _gesture_first(events)
    assert is_clean_reply(done.raw, BOTSON, "tagged"), done.raw
    assert done.raw.split("|")[0] == done.sentiment in ("happy", "sad", "serious"), "sentiment_cues: hospital is no greeting"


class _CountingModel:
    """The reference server's tokens of one reply, counted as they are read."""

    name = "openai:botson-reference"
    context_tokens = 16384

    def __init__(self, tokens: list[str]) -> None:
        self.tokens, self.read = tokens, 0

    async def stream(self, messages: Any, schema: Any, max_tokens: int) -> Any:
        for token in self.tokens:
            self.read += 1
            yield token

    def close(self) -> None:
        """Nothing to free."""


async def _tokens_to_first_piece(text: str, reply_format: str) -> int:
    """How many of the reference model's 4-character tokens arrive before the voice gets its first piece."""
    model = _CountingModel(tokenize(reply_text(text, reply_format)))
    async for event in Brain(BOTSON, [model], reply_format=reply_format).respond(text, 1):
        if isinstance(event, ReplySentence):
            return model.read
    raise AssertionError("no sentence")


async def test_the_first_piece_comes_seven_tokens_sooner_on_the_bench_turns() -> None:
    """The bench's utterances: 11-16 tokens before the first piece in JSON, 3-8 tagged (docs/latency.md)."""
    saved = [await _tokens_to_first_piece(text, "json") - await _tokens_to_first_piece(text, "tagged")
             for text in BENCH_UTTERANCES]
    assert min(saved) >= 7, saved
