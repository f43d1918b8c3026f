"""A reply never says a sentence twice as the person hears it: inside one streamed piece, or against recent replies."""

from __future__ import annotations

import json

import pytest

from botson.brain.brain import Brain
from botson.brain.budget import OFFER_MORE, WordBudget
from botson.brain.dialogue_eval import repeated
from botson.brain.repeats import RecentSentences, heard_sentences, keys_of
from botson.brain.scripted import ScriptedBackend
from botson.events import ReplyDone, ReplySentence
from botson.profile import load_profile

BOTSON = load_profile("botson")


def _reply(response: str, sentiment: str = "serious") -> str:
    """A well-formed reply in the schema's order."""
    return json.dumps({"Sentiment": sentiment, "Response": response})


async def _said(brain: Brain, text: str, turn: int) -> tuple[list[str], ReplyDone]:
    """The sentences handed to the voice, and ReplyDone, for one reply."""
    events = [e async for e in brain.respond(text, turn)]
    return [e.text for e in events if isinstance(e, ReplySentence)], events[-1]


@pytest.mark.parametrize(("text", "heard"), [
    ("I'm sorry. I'm sorry.", ["I'm sorry.", "I'm sorry."]),
    ("Sorry.Sorry! Oh no. Oh no.", ["Sorry.", "Sorry!", "Oh no.", "Oh no."]),
    ("Ask Dr. Lee at St. Mary's. Bye", ["Ask Dr. Lee at St. Mary's.", "Bye"]),
    ("It is 3.5 metres tall!!! Wow?", ["It is 3.5 metres tall!!!", "Wow?"]),
])
def test_sentences_are_split_as_they_are_heard_however_short(text, heard):
    assert heard_sentences(text) == heard


@pytest.mark.parametrize(("piece", "spoken"), [
    ("I'm sorry. I'm sorry.", "I'm sorry."),
    ("Sorry. Sorry. I hope it gets better.", "Sorry. I hope it gets better."),
    ("Oh no. Oh no! That is sad.", "Oh no. That is sad."),
    ("No, no, that is fine.", "No, no, that is fine."),
    ("Sorry, I'm sorry. I'm sorry. What's your name?", "Sorry, I'm sorry. What's your name?"),
])
def test_a_repeat_inside_one_streamed_piece_is_not_spoken(piece, spoken):
    assert WordBudget(30, 1.0).take(piece) == spoken


def test_a_sentence_of_a_recent_reply_is_dropped_from_a_piece_and_the_window_forgets():
    recent = RecentSentences(replies=2)
    recent.add_reply(["I'm sorry to hear that. Is he okay?"])
    budget = WordBudget(30, 1.0, recent.keys())
    assert budget.take("I'm SORRY to hear that! I hope he gets better.") == "I hope he gets better."
    assert budget.take("Is he okay?") is None and budget.repeats == 2
    recent.add_reply(["Hello."])
    recent.add_reply(["Bye."])
    assert keys_of(["I'm sorry to hear that."]).isdisjoint(recent.keys())


async def test_a_looping_model_is_never_heard_twice_in_a_conversation():
    """Loops inside a piece, across replies, an answer asked for twice and the offer to go on: no sentence heard twice."""
    rome = ["Rome grew from a small town into a great empire over many hundreds of years.",
            "Its roads still stand today and people from everywhere walk on them.",
            "Its laws spread across Europe and far beyond it, and judges still read them.",
            "The Colosseum held fifty thousand people who came to watch the games there.",
            "Its emperors built temples, baths and long aqueducts that carried water to the city."]
    backend = (ScriptedBackend("embedded:SmolLM2-135M-Instruct.Q4_1", chunk_chars=64)
               .say(_reply("I'm sorry. I'm sorry. I'm not sure.", "sad"))
               .say(_reply("I'm sorry. I'm not sure.", "sad"))
               .say(_reply(" ".join(rome[:3])))
               .say(_reply(" ".join([rome[0], *rome[2:]]))))
    brain = Brain(BOTSON, [backend])
    heard: list[str] = []
    for turn, text in enumerate(["My dog is ill.", "He won't eat.", "Tell me about Rome.", "And Roman law?",
                                 "Hi, I'm Priya.", "What's my name?", "What's my name?"], start=1):
        spoken, done = await _said(brain, text, turn)
        assert repeated(done.text, frozenset(keys_of(heard))) == 0, done.text
        heard.append(done.text)
    assert heard[0] == "I'm sorry. I'm not sure."
    assert heard[2].endswith(OFFER_MORE) and heard[3].endswith("Shall I tell you more?")
    assert heard[5] == "Your name is Priya." and heard[6] == "As I said, your name is Priya."
