"""Memory: facts from the person's words and the model's field, back in every prompt; participant memory."""

from __future__ import annotations

import dataclasses
import json
from importlib import resources

from botson.brain.brain import Brain, reply_schema
from botson.brain.memory import (
    MAX_FACTS,
    MAX_NOTED_PER_TURN,
    Memory,
    clean_noted,
    facts_in,
    noted_field,
)
from botson.brain.memory_store import ParticipantMemory
from botson.brain.scripted import ScriptedBackend
from botson.profile import load_profile
from botson.study.store import withdraw

BOTSON = load_profile("botson")
SMALL = "embedded:SmolLM2-135M-Instruct.Q4_1"
"""A small model's name: memory's rules answer its ask-backs (brain.memory_answers = "auto")."""


def _reply(text: str, sentiment: str = "happy", **extra: object) -> str:
    """A raw reply as the model would give it."""
    return json.dumps({"Sentiment": sentiment, "Response": text, **extra})


async def _say(brain: Brain, text: str) -> None:
    """One turn, its events drained."""
    async for _ in brain.respond(text, 1):
        pass


def test_rules_find_a_name_and_the_latest_wins():
    """'I'm Tom' then 'my real name is Oliver': Oliver; adjectives after I'm are not names."""
    memory = Memory()
    memory.hear("Hey, I'm Tom.")
    memory.hear("Actually, my real name is Oliver. Tom was a joke.")
    assert memory.note() == "You are talking with Oliver."
    assert facts_in("I'm so tired, I am fine, I'm Sorry") == []
    assert facts_in("Hello, call me Marcus.") == [("name", "Marcus")]


def test_rules_find_pets_family_work_and_likes():
    """The common facts become short sentences about the person, by name once it is known."""
    memory = Memory()
    for said in ("Hi, my name is Aisha.", "My dog Rex is sick.", "I work as a nurse.", "I really love jazz music."):
        memory.hear(said)
    assert memory.note() == ("You are talking with Aisha. Aisha's dog is called Rex. Aisha works as a nurse. "
                             "Aisha likes jazz music.")


def test_a_garbage_or_huge_remember_field_is_capped_and_cleaned():
    """Non-strings, one-word and letterless items go; long items are cut; at most three a turn."""
    noted = clean_noted([42, "x" * 500, "{}{}[]", "ok", "<b>likes</b> green tea", "likes green tea",
                         "has a red bike and rides it to school every single morning before the bell rings at eight",
                         *["owns a small boat"] * 100])
    assert noted[0] == "b likes b green tea" or noted[0].endswith("green tea")
    assert len(noted) == MAX_NOTED_PER_TURN and all(len(n) <= 80 for n in noted)
    assert clean_noted("is learning to paint") == ["is learning to paint"] and clean_noted({"a": 1}) == []
    memory = Memory()
    for i in range(40):
        memory.note_from_model([f"fact number {i} about them"])
    assert len(memory.facts) == MAX_FACTS


def test_noted_field_reads_the_raw_reply():
    """The memory field is read from the raw JSON (any case of its name); a cut-off list is skipped."""
    assert noted_field(_reply("Hi", remember=["has a cat"]), "Remember") == ["has a cat"]
    assert noted_field('{"Sentiment": "happy", "Response": "Hi", "Remember": ["likes te', "Remember") is None
    assert noted_field("no json", "Remember") is None


async def test_the_note_goes_into_the_next_prompt_before_the_latest_words():
    """A name heard in one turn is a system note just before the person's words in the next."""
    backend = ScriptedBackend().say(_reply("Hello Priya!", "greeting")).say(_reply("You are Priya.", "serious"))
    brain = Brain(dataclasses.replace(BOTSON, memory_note=True), [backend])
    await _say(brain, "Hi Botson, I'm Priya.")
    await _say(brain, "Tell me a joke about robots.")
    first, second = backend.requests
    assert all(m["role"] != "system" for m in first[1:])  # nothing known yet: no note
    assert second[-2] == {"role": "system", "content": "You are talking with Priya."}
    assert second[-1]["content"] == "Tell me a joke about robots." and second[0] == first[0]  # the pre-prompt is unchanged


async def test_the_model_field_is_in_the_schema_and_taken_into_memory(tmp_path):
    """A profile naming a memory field gets it in the schema (after Response) and its facts in the note."""
    profile_file = tmp_path / "small.toml"
    text = resources.files("botson.profiles").joinpath("botson.toml").read_text()
    profile_file.write_text(text.replace("memory_note = false", 'memory_note = true\nremember_field = "Remember"', 1))
    profile = load_profile(str(profile_file))
    assert list(reply_schema(profile, remember=True)["properties"]) == ["Sentiment", "Response", "Remember"]
    assert list(reply_schema(profile)["properties"]) == ["Sentiment", "Response"]
    backend = ScriptedBackend().say(_reply("Nice!", Remember=["plays chess on Sundays"])).say(_reply("Chess!"))
    brain = Brain(profile, [backend])
    await _say(brain, "I play chess on Sundays.")
    await _say(brain, "Tell me a fact about chess.")
    assert "plays chess on Sundays." in backend.requests[1][-2]["content"]


async def test_paper_profile_and_memory_off_remember_nothing():
    """The paper profile never remembers (its prompt is word for word); nor does brain.memory = off."""
    for brain in (Brain(load_profile("paper"), [ScriptedBackend()]), Brain(BOTSON, [ScriptedBackend()], memory="off")):
        backend = brain.backends[0]
        assert isinstance(backend, ScriptedBackend)
        backend.say(_reply("Hello Sam!")).say(_reply("Hi."))
        await _say(brain, "My name is Sam.")
        await _say(brain, "Hello again.")
        assert all(m["role"] != "system" for m in backend.requests[1][1:])
        assert brain.memory_mode == "off" and not brain.memory.facts


async def test_a_speculative_reply_not_committed_leaves_memory_alone():
    """Facts go in with the reply: a dropped speculation teaches the brain nothing."""
    brain = Brain(BOTSON, [ScriptedBackend().say(_reply("Hello Ann!"))])
    pending = brain.speculate("I'm Ann.")
    async for _ in pending.events:
        pass
    assert not brain.memory.facts
    pending.commit()
    assert brain.memory.note() == "You are talking with Ann."


async def test_conversation_memory_starts_empty_and_participant_memory_carries_over(tmp_path):
    """conversation: a new conversation forgets; participant: the stored facts come back, withdrawal deletes them."""
    brain = Brain(BOTSON, [ScriptedBackend().say(_reply("Hi Jo!"))])
    await _say(brain, "My name is Jo.")
    brain.new_conversation(facts=[("name", "Jo")])
    assert not brain.memory.facts  # conversation memory ignores stored facts
    path = tmp_path / "study.sqlite"
    store = ParticipantMemory(path)
    brain = Brain(BOTSON, [ScriptedBackend().say(_reply("Hi Jo!")).say(_reply("Yes, Jo."))], memory="participant")
    brain.new_conversation(store.load("pilot", "P01"), keep=lambda facts: store.save("pilot", "P01", facts))
    await _say(brain, "My name is Jo and I study biology.")
    brain.new_conversation(store.load("pilot", "P01"), keep=lambda facts: store.save("pilot", "P01", facts))
    assert brain.memory.note() == "You are talking with Jo. Jo studies biology."
    store.close()
    result = withdraw(path, "pilot", "P01")
    assert result.rows["participant_memory"] == 1
    assert ParticipantMemory(path).load("pilot", "P01") == []


async def test_asking_back_for_a_fact_is_answered_from_memory():
    """'What's my name?' after a name was given: memory answers, no model call; unknown facts go to the model."""
    backend = ScriptedBackend(SMALL).say(_reply("Hi Oliver!", "greeting")).say(_reply("I don't know yet.", "serious"))
    brain = Brain(BOTSON, [backend])
    await _say(brain, "My name is Oliver and my dog is called Rex.")
    events = [e async for e in brain.respond("What's my name?", 2)]
    done = events[-1]
    assert done.text == "Your name is Oliver." and done.model == "memory" and done.repaired == ["answered from memory"]
    again = [e async for e in brain.respond("Do you remember my name?", 3)][-1]
    assert again.text == "As I said, your name is Oliver."  # asked twice, answered twice in new words
    assert Memory(brain.memory.items()).answer("What's the name of my dog?") == "Your dog is called Rex."
    await _say(brain, "Where am I from?")  # not known: the model answers
    assert len(backend.requests) == 2
    assert Memory().answer("What's my name? I told you earlier, when we talked about dogs and cats.") == ""


async def test_a_sentence_from_an_earlier_reply_is_not_said_again():
    """Small models copy their last reply: its sentences are dropped; with nothing new, a fresh acknowledgement."""
    backend = (ScriptedBackend().say(_reply("How are you? I like robots."))
               .say(_reply("How are you? Tell me more.")).say(_reply("How are you?")))
    brain = Brain(BOTSON, [backend])
    said = []
    for text in ("Hi.", "I'm fine.", "Ok."):
        said.append([e async for e in brain.respond(text, 1)][-1].text)
    assert said == ["How are you? I like robots.", "Tell me more.", "That sounds lovely!"]  # nothing new: a fresh line


async def test_the_small_model_profile_never_says_more_than_30_words():
    """botson's word_budget_slack = 1.0: a 33-word sentence after a short one is held, a long first one is cut."""
    long_sentence = " ".join(["word"] * 33) + "."
    backend = ScriptedBackend().say(_reply(f"Yes. {long_sentence}")).say(_reply(" ".join(["more"] * 45) + "."))
    brain = Brain(BOTSON, [backend])
    for text in ("Tell me a story.", "Tell me another."):
        done = [e async for e in brain.respond(text, 1)][-1]
        assert len(done.text.removesuffix("Shall I go on?").split()) <= 30


async def test_a_tagged_participant_is_remembered_in_the_record_file(tmp_path):
    """start_conversation (the robot's): facts kept in the Recorder's SQLite file by study and participant."""
    from botson.brain.memory_store import start_conversation
    from botson.record.sqlite import Recorder

    path = tmp_path / "study.sqlite"
    Recorder(path).close()
    tags = {"study": "long", "participant": "P07"}
    brain = Brain(BOTSON, [ScriptedBackend().say(_reply("Hi Mia!"))], memory="participant")
    start_conversation(brain, path, tags)
    await _say(brain, "Hello, I'm Mia.")
    start_conversation(brain, path, tags)
    assert brain.memory.note() == "You are talking with Mia."
    start_conversation(brain, path, {"study": "long", "participant": "P08"})
    assert brain.memory.note() == ""
    start_conversation(brain, None, tags)  # no record: nothing to carry over
    assert brain.memory.note() == ""


async def test_the_small_model_profile_sends_no_note_but_answers_from_memory():
    """botson (memory_note = false): the prompt is unchanged; asking back is still answered from memory."""
    backend = ScriptedBackend(SMALL).say(_reply("Hello Priya!", "greeting")).say(_reply("Ha!"))
    brain = Brain(BOTSON, [backend])
    await _say(brain, "Hi Botson, I'm Priya.")
    await _say(brain, "Tell me a joke about robots.")
    assert all(m["role"] != "system" for m in backend.requests[1][1:])
    assert [e async for e in brain.respond("What is my name?", 3)][-1].text == "Your name is Priya."


def test_short_sentences_glued_in_pairs_are_still_said_once():
    """'I'm sorry. I'm sorry. ...' arrives as pairs of short sentences: each sentence after the first is a repeat."""
    from botson.brain.budget import WordBudget
    from botson.brain.sentences import split_sentences

    budget = WordBudget(30, 1.0)
    spoken = [budget.take(s) for s in split_sentences("I'm sorry. " * 12)]
    assert [s for s in spoken if s] == ["I'm sorry."] and budget.repeats == 11
    later = WordBudget(30, 1.0, frozenset({"i m sorry"}))  # said in an earlier reply
    assert later.take("I'm sorry. I'm sorry.") is None


def test_an_ask_back_reads_the_same_words_first_and_a_denied_fact_is_left_to_the_model():
    """'Actually my name is Dave. What's my name?' is Dave; 'It's Dave, not Pete. ...' is not answered 'Pete'."""
    memory = Memory()
    memory.hear("Hi, my name is Pete.")
    assert memory.answer("What's my name?") == "Your name is Pete."
    assert memory.answer("Actually my name is Dave. What's my name?") == "Your name is Dave."
    assert memory.answer("It's Dave, not Pete. What's my name?") == ""
    assert memory.answer("My name isn't Pete. What is my name?") == ""
    assert memory.answer("Do you remember my name? I was not sure you would.") == "Your name is Pete."
