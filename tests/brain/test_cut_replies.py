"""A reply the person cut (barge-in): the history keeps what they heard; a capable model is shown it marked as
cut where it stopped, a small one (which said the heard fragment again as its next reply) is not shown it."""

from __future__ import annotations

import json
import re

import pytest

from botson.brain.brain import Brain
from botson.brain.history import CUT_NOTE, UNANSWERED_NOTE, cut_marked
from botson.brain.reply_schema import reply_json
from botson.brain.scripted import ScriptedBackend
from botson.brain.summary import summary_request
from botson.config import ConfigError, load_config
from botson.demo import DEMO_INTERRUPTION
from botson.events import ReplyDone
from botson.profile import load_profile

BOTSON = load_profile("botson")
STORY, JOKE = DEMO_INTERRUPTION
DEMO_SO_FAR = [  # `make demo`'s first four turns, as SmolLM2 answered them in one run
    ("Hello Botson! My name is Sam.", "greeting", "Hello Sam! I'm here to help you with your project."),
    ("I am stuck on my crossword. What is a five letter word for happy?", "serious",
     "That would be a five-letter word for happy."),
    ("Thank you! Can you do a little dance for me?", "dance", "I'm sorry, I'm so sorry. What's the next word?"),
    ("Do you remember my name?", "serious", "Your name is Sam."),
]
SMALL = "embedded:SmolLM2-135M-Instruct.Q4_1"


def _cut_story(brain: Brain, written: str, heard: str) -> None:
    """The demo so far, then the story the model wrote, cut by the person after `heard`."""
    for turn, (said, sentiment, answer) in enumerate(DEMO_SO_FAR, 1):
        brain.history.add(said, reply_json(sentiment, answer), turn)
    brain.history.add(STORY, reply_json("serious", written), 5)  # as respond() leaves it
    brain.note_interrupted(5, STORY, heard, "serious")


def _words(text: str) -> list[str]:
    """Lower-case words, punctuation gone."""
    return re.sub(r"[^a-z' ]", " ", text.lower()).split()


async def _answer(brain: Brain, text: str, turn: int = 6) -> ReplyDone:
    """The ReplyDone of one reply."""
    done = [event async for event in brain.respond(text, turn)][-1]
    assert isinstance(done, ReplyDone)
    return done


@pytest.mark.parametrize(("written", "heard"), [
    ("That would be a long story about a little robot who lives by the sea.", "That would be"),
    ("A little robot, a sea-sponger, who lives by the sea.", "A little robot,"),
])
async def test_the_small_model_does_not_say_the_heard_fragment_again(embedded, written: str, heard: str) -> None:
    """`make demo`'s barge-in: SmolLM2 answered the joke request with exactly the cut reply's heard words."""
    brain = Brain(BOTSON, [embedded])
    _cut_story(brain, written, heard)
    done = await _answer(brain, JOKE)
    response = json.loads(done.raw)["Response"]
    assert _words(response) != _words(heard), f"the model said the fragment again: {done.raw}"
    assert json.loads(brain.history.exchanges[4][1]["content"])["Response"] == heard, "the history keeps it"
    shown = brain.messages_for(JOKE, cut_replies=brain.cut_replies_for(embedded))
    assert STORY not in [m["content"] for m in shown], "the model is not shown the cut exchange"


async def test_a_capable_model_sees_the_cut_reply_marked_where_it_stopped() -> None:
    model = ScriptedBackend("openai:gpt-4o").say(reply_json("happy", "Why did the robot cross the road?"))
    brain = Brain(BOTSON, [model], reply_format="json")
    _cut_story(brain, "That would be a long story about a little robot.", "That would be")
    await _answer(brain, JOKE)
    sent = model.requests[0]
    story_at = [m["content"] for m in sent].index(STORY)
    assert sent[story_at + 1]["content"] == reply_json("serious", f"That would be— {CUT_NOTE}")
    assert json.loads(brain.history.exchanges[4][1]["content"])["Response"] == "That would be", \
        "the history itself keeps the heard words"
    assert f"Botson: That would be— {CUT_NOTE}" in summary_request(brain.history, 5)[1]["content"]


async def test_the_tagged_form_carries_the_mark() -> None:
    model = ScriptedBackend("openai:gpt-4o").say("happy|Here is one.")
    brain = Brain(BOTSON, [model], reply_format="tagged")
    _cut_story(brain, "A little robot, a sea-sponger, who lives by the sea.", "A little robot,")
    await _answer(brain, JOKE)
    assert f"serious|A little robot— {CUT_NOTE}" in [m["content"] for m in model.requests[0]]


async def test_a_small_model_is_not_shown_the_cut_exchange_even_as_a_fallback() -> None:
    """GPT-4o fails before its first word; the embedded model answers without the cut exchange."""
    capable = ScriptedBackend("openai:gpt-4o").fail("down")
    small = ScriptedBackend(SMALL).say(reply_json("happy", "Why did the robot cross the road?"))
    brain = Brain(BOTSON, [capable, small])
    _cut_story(brain, "That would be a long story.", "That would be")
    done = await _answer(brain, JOKE)
    assert done.model == SMALL
    assert STORY in [m["content"] for m in capable.requests[0]]
    shown = [m["content"] for m in small.requests[0]]
    assert STORY not in shown and reply_json("serious", "That would be") not in shown
    assert not any(CUT_NOTE in content for content in shown)
    assert shown[-1] == JOKE and DEMO_SO_FAR[-1][0] in shown, "the rest of the dialogue is there"


@pytest.mark.parametrize(("name", "setting", "marked"), [
    (SMALL, "marked", True), ("openai:gpt-4o", "dropped", False), ("ollama:llama3.1:8b", "auto", True),
    ("ollama:qwen2.5:0.5b", "auto", False),
])
async def test_brain_cut_replies_chooses_per_backend(name: str, setting: str, marked: bool) -> None:
    model = ScriptedBackend(name).say(reply_json("happy", "Here is one."))
    brain = Brain(BOTSON, [model], reply_format="json", cut_replies=setting)
    _cut_story(brain, "That would be a long story.", "That would be")
    await _answer(brain, JOKE)
    assert (STORY in [m["content"] for m in model.requests[0]]) is marked


def test_a_wrong_cut_replies_is_one_clear_line() -> None:
    with pytest.raises(ConfigError, match=r"^brain.cut_replies = 'hidden': allowed values are auto, marked, "
                                          r"dropped$"):
        load_config(overrides={"brain.cut_replies": "hidden"})
    with pytest.raises(ValueError, match=r"^brain.cut_replies = 'x': allowed values are auto, marked, dropped$"):
        Brain(BOTSON, [], cut_replies="x")


def test_the_mark_follows_the_heard_words() -> None:
    assert cut_marked("A little robot,") == f"A little robot— {CUT_NOTE}"
    assert cut_marked("Hello Sam. ") == f"Hello Sam. {CUT_NOTE}", "a whole sentence keeps its full stop"


async def test_a_cut_before_any_word_leaves_the_exchange_out_for_every_model() -> None:
    model = ScriptedBackend("openai:gpt-4o").say(reply_json("happy", "Here is one."))
    brain = Brain(BOTSON, [model], reply_format="json")
    _cut_story(brain, "That would be a long story.", "")
    await _answer(brain, JOKE)
    assert STORY not in [m["content"] for m in model.requests[0]]
    assert len(brain.history.exchanges) == len(DEMO_SO_FAR) + 1, "the four turns and the joke"


@pytest.mark.parametrize(("name", "shown"), [("openai:gpt-4o", True), (SMALL, False)])
async def test_a_question_left_unanswered_by_a_new_turn_stays_asked(name: str, shown: bool) -> None:
    """Full duplex: the person heard no word of the reply and said something new past the window; a capable
    model sees the question asked and unanswered, a small one (which copies the last assistant turn) does not."""
    model = ScriptedBackend(name).say(reply_json("happy", "Here is one."))
    brain = Brain(BOTSON, [model], reply_format="json")
    _cut_story(brain, "That would be a long story.", "")
    brain.note_unanswered(5, STORY, "serious")
    await _answer(brain, JOKE)
    sent = [m["content"] for m in model.requests[0]]
    assert (STORY in sent) is shown
    assert (reply_json("serious", UNANSWERED_NOTE) in sent) is shown
    assert brain.history.exchanges[4] == ({"role": "user", "content": STORY},
                                          {"role": "assistant", "content": reply_json("serious", "")})
    assert cut_marked("") == UNANSWERED_NOTE
