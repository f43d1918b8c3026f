"""The Brain's contract: event order, word budget, history, fallback and the last-resort apology."""

from __future__ import annotations

import json

from botson.brain.brain import APOLOGY_TEXT, Brain
from botson.brain.budget import OFFER_MORE
from botson.brain.scripted import ScriptedBackend
from botson.events import FirstToken, ReplyDone, ReplySentence, SentimentKnown, StageError
from botson.profile import load_profile

BOTSON = load_profile("botson")
LONG = ("Rome was founded long ago on seven hills by the river. It grew from a small town into a great empire. "
        "Its roads and laws spread across Europe and beyond. Many of its old buildings still stand today. "
        "People visit the Colosseum every single day of the year.")


async def _events(brain: Brain, text: str, turn: int = 1) -> list:
    """All events of one reply."""
    return [event async for event in brain.respond(text, turn)]


def _reply(sentiment: str, response: str) -> str:
    """A well-formed reply in the schema's order."""
    return json.dumps({"Sentiment": sentiment, "Response": response})


async def test_event_order_sentiment_before_sentences():
    """FirstToken, SentimentKnown, ReplySentence..., ReplyDone, each turn-numbered."""
    backend = ScriptedBackend().say(_reply("happy", "That is great news! Tell me about your puppy."))
    events = await _events(Brain(BOTSON, [backend]), "I got a puppy", turn=3)
    assert [type(e) for e in events] == [FirstToken, SentimentKnown, ReplySentence, ReplySentence, ReplyDone]
    assert {e.turn for e in events} == {3}
    done = events[-1]
    assert done.sentiment == "happy" and done.text == "That is great news! Tell me about your puppy."
    assert done.model == "scripted" and done.repaired == []


async def test_history_grows_and_new_conversation_resets():
    """The whole dialogue goes to the model; a button press starts again from the pre-prompt."""
    backend = ScriptedBackend().say(_reply("greeting", "Hi!")).say(_reply("serious", "Paris.")).say(
        _reply("greeting", "Hello again!"))
    brain = Brain(BOTSON, [backend])
    await _events(brain, "hello")
    await _events(brain, "capital of France?")
    second = backend.requests[1]
    assert second[0]["role"] == "system" and second[-1]["content"] == "capital of France?"
    assert any(m["content"] == "hello" for m in second)
    brain.new_conversation()
    await _events(brain, "hi")
    assert not any(m["content"] == "hello" for m in backend.requests[2])
    assert backend.requests[2][: len(brain.prompt)] == brain.messages_for("", reply_format="tagged")[: len(brain.prompt)]


async def test_long_reply_is_held_and_offered_next_turn():
    """Over the budget: whole sentences up to it, an offer to go on, and the rest on 'yes'."""
    backend = ScriptedBackend().say(_reply("serious", LONG))
    brain = Brain(BOTSON, [backend])
    events = await _events(brain, "tell me about Rome")
    sentences = [e.text for e in events if isinstance(e, ReplySentence)]
    assert sentences[-1] == OFFER_MORE
    spoken = " ".join(sentences[:-1])
    assert len(spoken.split()) <= BOTSON.word_budget * 1.2 and LONG.startswith(spoken)
    assert any("held" in r for r in events[-1].repaired)
    more = await _events(brain, "yes please")
    rest = " ".join(e.text for e in more if isinstance(e, ReplySentence))
    assert "Colosseum" in rest or OFFER_MORE in rest
    assert more[-1].model == "held" and len(backend.requests) == 1


async def test_new_question_drops_held_text():
    """A different question goes to the model, not to the held text."""
    backend = ScriptedBackend().say(_reply("serious", LONG)).say(_reply("dance", "Let's dance!"))
    brain = Brain(BOTSON, [backend])
    await _events(brain, "tell me about Rome")
    events = await _events(brain, "can you dance?")
    assert events[-1].text == "Let's dance!" and events[-1].sentiment == "dance"


async def test_fallback_when_first_backend_fails():
    """A failing backend yields a StageError and the next one answers."""
    broken = ScriptedBackend(name="cloud").fail("connection refused", transient=True)
    local = ScriptedBackend(name="local").say(_reply("greeting", "Hello!"))
    events = await _events(Brain(BOTSON, [broken, local]), "hi")
    errors = [e for e in events if isinstance(e, StageError)]
    assert len(errors) == 1 and "cloud" in errors[0].message and errors[0].stage == "brain"
    assert events[-1].model == "local" and events[-1].text == "Hello!"
    assert sum(isinstance(e, FirstToken) for e in events) == 1


async def test_failure_mid_reply_finishes_what_was_said():
    """Once a sentence was spoken, a failure finishes the reply rather than starting over."""
    broken = ScriptedBackend(name="cloud").fail("stream broke", after=_reply("sad", "I am so sorry. You must")[:-2])
    local = ScriptedBackend(name="local").say(_reply("happy", "never used"))
    events = await _events(Brain(BOTSON, [broken, local]), "my cat died")
    done = events[-1]
    assert isinstance(done, ReplyDone) and done.model == "cloud" and done.sentiment == "sad"
    assert done.text.startswith("I am so sorry.")
    assert local.requests == []


async def test_apology_when_every_backend_fails():
    """The last resort: a spoken apology with the serious gesture."""
    events = await _events(Brain(BOTSON, [ScriptedBackend().fail("down"), ScriptedBackend().fail("down")]), "hi")
    assert [type(e) for e in events] == [StageError, StageError, SentimentKnown, ReplySentence, ReplyDone]
    assert events[-1].text == APOLOGY_TEXT and events[-1].sentiment == "serious"


async def test_no_backends_still_answers():
    """Even with no backend at all the robot says something."""
    events = await _events(Brain(BOTSON, []), "hi")
    assert events[-1].text == APOLOGY_TEXT


async def test_slow_backend_times_out_and_falls_back():
    """A backend that stalls past the reply timeout hands over to the next."""
    slow = ScriptedBackend(name="slow").say(_reply("happy", "too late"), delay_s=0.5)
    local = ScriptedBackend(name="local").say(_reply("greeting", "Hi!"))
    events = await _events(Brain(BOTSON, [slow, local], reply_timeout_s=0.3), "hi")
    assert any(isinstance(e, StageError) and "within" in e.message for e in events)
    assert events[-1].model == "local"


async def test_unusable_reply_still_speaks():
    """Garbage from the model becomes the 'didn't catch that' reply with the fallback sentiment."""
    events = await _events(Brain(BOTSON, [ScriptedBackend().say("}}}{{{")]), "hi")
    assert events[-1].sentiment == "serious" and "empty reply" in events[-1].repaired
    assert [e for e in events if isinstance(e, ReplySentence)]


async def test_paper_placeholder_is_never_spoken():
    """The 135M model's copy of the paper's 'x' becomes the 'didn't catch that' reply, not 'x'."""
    events = await _events(Brain(load_profile("paper"), [ScriptedBackend().say('{"Sentiment": "sad", "Response": "x"}')]), "hi")
    spoken = [e.text for e in events if isinstance(e, ReplySentence)]
    assert spoken and "x" not in spoken and "placeholder reply" in events[-1].repaired


async def test_a_looping_model_says_each_sentence_once():
    """SmolLM2 sometimes repeats one sentence; the robot says it once and notes the repair."""
    looped = "I'm glad to hear you're enjoying your trip. " * 3 + "I'm GLAD to hear you're enjoying your trip!"
    backend = ScriptedBackend().say(_reply("happy", looped))
    events = await _events(Brain(BOTSON, [backend]), "Do you remember my name?")
    spoken = [e.text for e in events if isinstance(e, ReplySentence)]
    assert spoken == ["I'm glad to hear you're enjoying your trip."]
    done = events[-1]
    assert done.text == "I'm glad to hear you're enjoying your trip."
    assert "3 repeated sentences dropped" in done.repaired
