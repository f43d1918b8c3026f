"""Memory rules and answers in many phrasings: names, work, family, pets, places, likes; advice is left to the model."""

from __future__ import annotations

import pytest

from botson.brain.memory import Memory
from botson.brain.memory_recall import is_ask_back, to_second_person
from botson.brain.memory_rules import facts_in


def _told(*said: str) -> Memory:
    """A memory that heard these utterances, in order."""
    memory = Memory()
    for text in said:
        memory.hear(text)
    return memory


@pytest.mark.parametrize("said", ["the name's Rosa", "Everyone calls me Rosa.", "Good evening, it's Rosa here.",
                                  "Hi, Rosa here.", "I go by Rosa", "my name is rosa", "You can call me Rosa.",
                                  "Hello, I'm Rosa, visiting from Peru."])
def test_a_name_said_in_many_ways_is_kept(said):
    """Every usual way of giving a name keeps it (capitalised), and asking back gets it."""
    assert dict(facts_in(said)).get("name") == "Rosa"
    assert _told(said).answer("Can you remember what I'm called?") == "Your name is Rosa."


@pytest.mark.parametrize("said", ["I'm so tired.", "I'm Japanese.", "I'm Spanish and proud.", "It's Monday here.",
                                  "I'm a bit tired.", "What is my daughter's name?"])
def test_feelings_nationalities_and_questions_are_not_facts(said):
    """'I'm tired', 'I'm Japanese', a question: no name, no job."""
    assert "name" not in dict(facts_in(said)) and "job" not in dict(facts_in(said))


@pytest.mark.parametrize(("said", "asked", "expected"), [
    ("I'm a vet, so I look after animals.", "What is it I do for work?", "You are a vet."),
    ("I'm an engineer.", "What's my profession?", "You are an engineer."),
    ("I work as a nurse.", "Do you remember my job?", "You work as a nurse."),
    ("We got a puppy, we called him Pepper. Luna is my cat.", "What's my cat's name?", "Your cat is called Luna."),
    ("I just adopted a puppy called Pepper!", "What is my dog called?", "Your puppy is called Pepper."),
    ("My husband Paul is cooking tonight.", "Who is cooking tonight?", "Your husband Paul is cooking tonight."),
    ("I've got two kids, Max and Emma.", "What are my children called?", "You have two kids, Max and Emma."),
    ("My sister's name is Mia.", "What's my sister called?", "Your sister is called Mia."),
    ("I come from Brazil but I live in Berlin now.", "Where did I grow up?", "You are from Brazil."),
    ("I come from Brazil but I live in Berlin now.", "Which city do I live in?", "You live in Berlin."),
    ("I just moved to Leeds.", "Which town did I move to?", "You live in Leeds."),
    ("Green is my favourite colour.", "What's my favourite colour?", "Your favourite colour is Green."),
    ("My favourite food is pizza.", "What food do I love most?", "Your favourite food is pizza."),
    ("I'm really into chess, I play every weekend.", "What game do I play?", "You like chess."),
    ("I turned nine today!", "How old am I?", "You are nine years old."),
    ("I teach maths at a secondary school.", "What subject do I teach?", "You teach maths at a secondary school."),
    ("My grandson is called Theo. He loves dinosaurs.", "What does he love?", "He loves dinosaurs."),
])
def test_asking_back_is_answered_in_the_second_person(said, asked, expected):
    """Facts by kind, and other statements by their words, come back as 'you'/'your'."""
    assert _told(said).answer(asked) == expected


def test_the_latest_name_wins_and_advice_goes_to_the_model():
    """A corrected name replaces the joke one; 'what should I do with my dog?' and open questions get ''."""
    memory = _told("Hello, I'm Chloe.", "Sorry, I misspoke, my name is actually Zoe.", "My dog Rex is sick.")
    assert memory.answer("What did I say my name was?") == "Your name is Zoe."
    for asked in ("What should I do with my dog?", "What is the capital of Australia?", "What's your name?",
                  "How do I make my dog happy?", "Tell me a story about a dog and a cat and a very long journey home."):
        assert memory.answer(asked) == "", asked
    assert not is_ask_back("I love my dog.") and is_ask_back("remind me of my name")


def test_second_person_keeps_names_and_sentence_case():
    """I/my/we become you/your; 'you' becomes 'me'; names keep their capitals."""
    assert to_second_person("I told you my dog Rex was sick.") == "You told me your dog Rex was sick."
    assert to_second_person("I was born in Lima.") == "You were born in Lima."
    assert to_second_person("We live in Oslo and I'm happy.") == "You live in Oslo and you're happy."


async def test_facts_are_kept_even_when_every_backend_failed():
    """The person said their name while the model was down: memory still has it for the next question."""
    from botson.brain.brain import Brain
    from botson.brain.scripted import ScriptedBackend
    from botson.profile import load_profile

    backend = ScriptedBackend().fail("model down")
    brain = Brain(load_profile("botson"), [backend])
    first = [e async for e in brain.respond("Hi, I'm Priya.", 1)][-1]
    assert first.model == "apology"
    assert [e async for e in brain.respond("What's my name?", 2)][-1].text == "Your name is Priya."


@pytest.mark.parametrize(("said", "asked", "expected"), [
    ("Our parrot Mango can say hello.", "Which bird did I tell you about?", "Your parrot Mango can say hello."),
    ("I can't start my day without coffee.", "What drink do I need every morning?",
     "You can't start your day without coffee."),
    ("My wife's name is Ingrid and she is a doctor.", "What does my wife do?",
     "Your wife's name is Ingrid and she is a doctor."),
    ("I bake bread for a living.", "Do you recall my line of work?", "You bake bread for a living."),
    ("Hey, Nico speaking.", "What was my name?", "Your name is Nico."),
])
def test_a_question_meets_a_statement_through_its_category(said, asked, expected):
    """A parrot is a bird, coffee a drink; what a relative does comes from what was said about them."""
    assert _told(said).answer(asked) == expected
