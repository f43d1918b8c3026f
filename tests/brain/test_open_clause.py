"""A first clause handed to the voice early commits its sentence: the robot never says half a sentence it drops."""

from __future__ import annotations

import json

from botson.brain.brain import APOLOGY_TEXT, Brain
from botson.brain.budget import OFFER_MORE, WordBudget
from botson.brain.reply_events import LOST_THREAD
from botson.brain.scripted import ScriptedBackend
from botson.events import ReplyDone, ReplySentence
from botson.profile import load_profile

BOTSON = load_profile("botson")
"""The default profile: its first clause ("That would be,") goes to the voice before the sentence ends."""
STORY_REST = ("there was a little robot who lived by the sea and watched the boats come in "
              "every morning, with his friend the old grey gull, who told him stories of far away lands.")


def _reply(response: str, sentiment: str = "serious") -> str:
    """A well-formed reply in the schema's order."""
    return json.dumps({"Sentiment": sentiment, "Response": response})


async def _said(brain: Brain, text: str, turn: int) -> tuple[list[str], ReplyDone]:
    """The pieces handed to the voice, in order, and ReplyDone, for one reply."""
    events = [e async for e in brain.respond(text, turn)]
    return [e.text for e in events if isinstance(e, ReplySentence)], events[-1]


async def test_a_spoken_clause_keeps_its_sentence_when_the_rest_was_said_before():
    """The demo's joke turn: the rest of the sentence repeats a clause said before; the sentence is said whole."""
    backend = (ScriptedBackend("embedded:SmolLM2-135M-Instruct.Q4_1")
               .say(_reply("Dancing is great, a lot of fun!", "dance"))
               .say(_reply("That would be: a lot of fun!", "happy")))
    brain = Brain(BOTSON, [backend])
    await _said(brain, "Do you like dancing?", 1)
    pieces, done = await _said(brain, "Tell me a joke instead.", 2)
    assert pieces == ["That would be,", "a lot of fun!"]
    assert done.text == "That would be, a lot of fun!"
    assert not any("repeated" in note for note in done.repaired)


async def test_a_spoken_clause_keeps_its_sentence_over_the_word_budget():
    """A long first sentence after an early clause is spoken up to the budget's cut, not held whole."""
    backend = ScriptedBackend().say(_reply(f"Once upon a time, {STORY_REST} He loved the gull.", "happy"))
    pieces, done = await _said(Brain(BOTSON, [backend]), "Tell me a long story.", 1)
    assert pieces[0] == "Once upon a time,"
    assert pieces[1].startswith("there was a little robot") and pieces[1].endswith(".")
    assert len(" ".join(pieces[:2]).split()) <= BOTSON.word_budget
    assert pieces[-1] == OFFER_MORE and done.text.endswith(OFFER_MORE)


async def test_a_reply_cut_inside_the_clauses_sentence_closes_it_with_a_short_sentence():
    """The stream ends (max_tokens) inside the sentence whose clause was said: a short sentence closes it."""
    backend = ScriptedBackend().say('{"Sentiment": "serious", "Response": "That would be, a very old')
    pieces, done = await _said(Brain(BOTSON, [backend]), "What is the oldest tree?", 1)
    assert pieces == ["That would be,", LOST_THREAD]
    assert done.text == f"That would be, {LOST_THREAD}"
    assert "closed a first clause whose sentence was cut" in done.repaired


async def test_a_backend_failing_after_the_clause_closes_it_with_the_apology():
    """Nothing more of the sentence will come from a failed backend: the apology closes the clause."""
    backend = ScriptedBackend().fail("connection reset", after='{"Sentiment": "serious", "Response": "That would be, the')
    pieces, done = await _said(Brain(BOTSON, [backend]), "What is the oldest tree?", 1)
    assert pieces == ["That would be,", APOLOGY_TEXT]
    assert done.text == " ".join(pieces)


async def test_a_clause_said_before_waits_for_its_sentence_and_the_repeat_is_dropped_whole():
    """A repeated opener is not said early: its whole sentence is judged, and a repeated one is not said."""
    backend = (ScriptedBackend("embedded:SmolLM2-135M-Instruct.Q4_1")
               .say(_reply("That would be great, let's dance!", "dance"))
               .say(_reply("That would be great, let's dance! Watch my feet.", "dance")))
    brain = Brain(BOTSON, [backend])
    assert (await _said(brain, "Shall we dance?", 1))[0] == ["That would be great,", "let's dance!"]
    pieces, done = await _said(brain, "Dance with me!", 2)
    assert pieces == ["Watch my feet."]
    assert "1 repeated sentences dropped" in done.repaired


async def test_a_rest_that_only_loops_the_clause_is_not_said():
    """The demo's SmolLM2 turn: "I'm sorry, I'm sorry." says the clause, then goes on with the next sentence."""
    backend = ScriptedBackend().say(_reply("I'm sorry, I'm sorry. What's a word for happy?", "sad"))
    pieces, done = await _said(Brain(BOTSON, [backend]), "What is a word for happy?", 1)
    assert pieces == ["I'm sorry,", "What's a word for happy?"]
    assert "1 repeated clauses dropped" in done.repaired


async def test_a_clause_left_alone_gets_a_fresh_line():
    """The demo's story turn: the rest loops the clause and the next sentence is a repeat: 'I'm sorry,' alone
    would end the reply on a comma, so a fresh acknowledgement follows."""
    backend = (ScriptedBackend("embedded:SmolLM2-135M-Instruct.Q4_1")
               .say(_reply("That would be happy. What's the next one?"))
               .say(_reply("I'm sorry, I'm sorry. What's the next one?")))
    brain = Brain(BOTSON, [backend])
    await _said(brain, "A word for glad?", 1)
    pieces, done = await _said(brain, "Tell me a story.", 2)
    assert pieces == ["I'm sorry,", "I see."]
    assert "closed a lone first clause with a fresh line" in done.repaired


def test_a_whole_sentence_after_a_clause_is_judged_as_one_and_later_sentences_still_drop_repeats():
    budget = WordBudget(30, 1.0, frozenset({"i love to dance"}))
    assert budget.take("Oh,", clause=True) == "Oh,"
    assert budget.take("I love to dance! I love to dance.") == "I love to dance!"
    assert budget.take("I love to dance.") is None and budget.repeats == 2
    assert budget.open_clause == ""
