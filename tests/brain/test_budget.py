"""The word budget and the history window."""

from __future__ import annotations

import pytest

from botson.brain.budget import WordBudget, asks_for_more, without_repeated_clauses
from botson.brain.history import History, approx_tokens
from botson.brain.prompt import prompt_messages, split_preprompt
from botson.profile import load_profile


def test_budget_speaks_whole_sentences_and_holds_the_rest():
    """Sentences are spoken while they fit; the first overrun and everything after it is held."""
    budget = WordBudget(10)
    assert budget.take("One two three four five six seven.") == "One two three four five six seven."
    assert budget.take("Eight nine ten eleven twelve thirteen.") is None
    assert budget.take("Short.") is None
    assert budget.held_text == "Eight nine ten eleven twelve thirteen. Short."


def test_budget_always_speaks_the_first_sentence():
    """A long first sentence is still spoken: the robot never goes silent."""
    budget = WordBudget(5)
    assert budget.take("This first sentence is longer than five words.") == "This first sentence is longer than five words."


def test_run_on_first_sentence_is_cut_at_a_comma():
    """A first sentence far over the budget is cut near it, at a comma; the rest is held."""
    budget = WordBudget(10)
    spoken = budget.take(", ".join(f"clause number {i}" for i in range(30)))
    assert spoken is not None and spoken.endswith("number 2.") and len(spoken.split()) <= 10
    assert budget.held_text.startswith("clause number 3,")


def test_a_model_stuck_in_a_loop_says_it_once():
    budget = WordBudget(10)
    assert budget.take("I'm sorry, " * 30 + "I'm") == "I'm sorry."
    assert budget.held_text == ""


@pytest.mark.parametrize("text", ["yes", "Yes please.", "go on", "Tell me more!", "okay, Botson", "sure thing"])
def test_asks_for_more(text):
    """Words that ask the robot to go on."""
    assert asks_for_more(text)


@pytest.mark.parametrize("text", ["What is the capital of France?", "no", "let's talk about dogs", ""])
def test_does_not_ask_for_more(text):
    """A new question moves on."""
    assert not asks_for_more(text)


def test_a_sentence_that_loops_is_said_once():
    budget = WordBudget(30)
    looped = "I'm sorry, I'm not allowed to do that, I'm sorry, I'm not allowed to do that."
    assert budget.take(looped) == "I'm sorry, I'm not allowed to do that."
    assert budget.repeated_clauses == 2


@pytest.mark.parametrize(("text", "said"), [
    ("No, no, that is fine.", "No, no, that is fine."),
    ("I like cats, dogs, and birds, I like cats, dogs!", "I like cats, dogs, and birds!"),
    ("Hello there, my friend.", "Hello there, my friend."),
    ("", ""),
    ("I'm sorry. I'm sorry. I'm sorry.", "I'm sorry."),
    ("A word for happy is a " + "-".join(["happy"] * 60), "A word for happy is a happy"),
    ("Dr. Smith is here, Dr. Smith is here.", "Dr. Smith is here."),
    ("It is very very good.", "It is very very good."),
])
def test_only_repeated_clauses_of_two_words_or_more_are_dropped(text, said):
    assert without_repeated_clauses(text)[0] == said


def test_history_drops_oldest_turns_never_the_prompt():
    """A long dialogue is cut to the window from the oldest end; the pre-prompt stays."""
    history = History()
    for i in range(50):
        history.add(f"question number {i} " + "word " * 40, f"answer number {i} " + "word " * 40)
    prompt = [{"role": "system", "content": "You are Botson."}]
    messages = history.fit(prompt, {"role": "user", "content": "last"}, context_tokens=1024, reply_tokens=100)
    assert messages[0] == prompt[0] and messages[-1]["content"] == "last"
    assert sum(approx_tokens(m) for m in messages) <= 1024 - 100
    assert "answer number 49" in messages[-2]["content"]
    assert not any("number 0 " in m["content"] for m in messages)
    assert [m["role"] for m in messages[1:-1]] == ["user", "assistant"] * ((len(messages) - 2) // 2)


def test_history_clips_a_huge_utterance():
    """An utterance longer than the window is cut rather than sent whole."""
    messages = History().fit([{"role": "system", "content": "x"}], {"role": "user", "content": "a " * 5000},
                             context_tokens=512, reply_tokens=100)
    assert len(messages[-1]["content"]) < 10000


def test_paper_prompt_is_sent_word_for_word():
    """The paper profile is one system message holding its pre-prompt exactly."""
    paper = load_profile("paper")
    assert prompt_messages(paper.preprompt) == [{"role": "system", "content": paper.preprompt}]


def test_example_turns_become_prior_messages():
    """An 'Example turns:' section becomes user/assistant messages after the system text."""
    system, pairs = split_preprompt("Be nice.\nExample turns:\nUser: hi\nBotson: {\"Response\": \"Hello!\"}\n")
    assert system == "Be nice." and pairs == [("hi", '{"Response": "Hello!"}')]
