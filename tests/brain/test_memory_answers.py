"""Who answers an ask-back ("What's my name?"): memory's rules for a small model, a capable model itself."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from botson.brain.brain import Brain
from botson.brain.discover import is_small_model
from botson.brain.scripted import ScriptedBackend
from botson.config import load_config
from botson.errors import ConfigError
from botson.events import ReplyDone
from botson.profile import load_profile

BOTSON = load_profile("botson")
SMOLLM = "embedded:SmolLM2-135M-Instruct.Q4_1"


def _reply(response: str, sentiment: str = "serious") -> str:
    """A well-formed reply in the schema's order."""
    return json.dumps({"Sentiment": sentiment, "Response": response})


async def _done(brain: Brain, text: str, turn: int) -> ReplyDone:
    """The ReplyDone of one reply."""
    return [e async for e in brain.respond(text, turn)][-1]


@pytest.mark.parametrize(("name", "small"), [
    (SMOLLM, True), ("embedded:my-model", True), ("ollama:qwen2.5:0.5b", True), ("ollama:llama3.2:1b", True),
    ("openai:gpt-4o", False), ("openai:gpt-4o-mini", False), ("ollama:llama3.1:8b", False),
    ("http://127.0.0.1:8080/v1|mistral", False),
])
def test_a_model_is_small_by_the_size_in_its_name(name, small):
    assert is_small_model(name) is small


@pytest.mark.parametrize(("name", "mode", "by_rules"), [
    (SMOLLM, "auto", True), ("openai:gpt-4o", "auto", False),
    ("openai:gpt-4o", "rules", True), (SMOLLM, "model", False),
])
async def test_an_ask_back_is_answered_by_the_rules_or_by_the_model_with_the_facts(name, mode, by_rules):
    """The botson profile sends no note to a model the rules answer for; a model that answers gets the facts."""
    backend = ScriptedBackend(name=name).say(_reply("Hello Priya!", "greeting")).say(_reply("You're Priya, of course!"))
    brain = Brain(BOTSON, [backend], memory_answers=mode)
    await _done(brain, "Hi, I'm Priya and my cat is called Biscuit.", 1)
    done = await _done(brain, "What's my name?", 2)
    if by_rules:
        assert done.model == "memory" and done.text == "Your name is Priya." and len(backend.requests) == 1
        return
    assert done.model == name and done.text == "You're Priya, of course!"
    note = backend.requests[1][-2]
    assert note["role"] == "system" and "Priya" in note["content"] and "Biscuit" in note["content"]


async def test_when_the_capable_model_fails_the_small_fallback_gets_the_rules_answer():
    capable = ScriptedBackend(name="openai:gpt-4o").say(_reply("Hello Priya!", "greeting")).fail("HTTP 500")
    small = ScriptedBackend(name=SMOLLM)
    brain = Brain(BOTSON, [capable, small])
    await _done(brain, "Hi, I'm Priya.", 1)
    done = await _done(brain, "What's my name?", 2)
    assert done.model == "memory" and done.text == "Your name is Priya." and small.requests == []


def test_memory_answers_is_checked_in_the_config(tmp_path: Path):
    path = tmp_path / "botson.toml"
    path.write_text('[brain]\nmemory_answers = "always"\n')
    with pytest.raises(ConfigError, match="brain.memory_answers = 'always': allowed values are auto, rules, model"):
        load_config(path)
    path.write_text('[brain]\nmemory_answers = "model"\n')
    assert load_config(path).brain.memory_answers == "model"
