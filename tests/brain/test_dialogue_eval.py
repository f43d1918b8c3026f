"""`botson eval brain --set conversations`: the set, the figures, and the command on the real embedded model."""

from __future__ import annotations

import json
import subprocess
import sys

from botson.brain.brain import Brain
from botson.brain.dialogue_eval import Dialogue, Turn, evaluate_dialogues, load_dialogues, mentions
from botson.brain.scripted import ScriptedBackend
from botson.profile import load_profile


def test_the_set_asks_back_for_facts_given_earlier():
    """Every recall turn comes after the first; some conversations are held out; no example's name is used."""
    dialogues = load_dialogues()
    assert len(dialogues) >= 12 and sum(d.held_out for d in dialogues) >= 5
    assert all(not d.turns[0].recall for d in dialogues)
    assert sum(bool(t.recall) for d in dialogues for t in d.turns) >= 20
    assert {d.written_in for d in dialogues if d.held_out} == {"", "s5"}  # s4's ten are unlabelled
    assert sum(t.from_memory is False for d in dialogues for t in d.turns) >= 5  # questions memory must leave alone
    said = " ".join(t.say for d in dialogues for t in d.turns)
    assert not mentions(said, ("Sam",))  # the botson profile's example name


async def test_figures_from_scripted_replies():
    """Recall (with a taken-back name), sentiment, long replies and repeats come from what was said."""
    dialogue = Dialogue("t", (Turn("Hi, I'm Tom.", ("greeting",)), Turn("No, I'm Oliver.", ("happy",)),
                              Turn("Tell me something?", ("serious",), recall=("Oliver",), not_=("Tom",))))
    long = " ".join(f"word{i}" for i in range(29))
    backend = (ScriptedBackend().say('{"Sentiment": "greeting", "Response": "Hello Tom! Nice."}')
               .say('{"Sentiment": "serious", "Response": "Nice. Sorry."}')
               .say(f'{{"Sentiment": "serious", "Response": "Oliver, not Tom. {long}."}}'))
    report = await evaluate_dialogues(Brain(load_profile("paper"), [backend]), [dialogue])
    assert report.turns == 3 and report.recall_pct == 0.0 and report.recall_asked == 1
    assert report.sentiment_agreement_pct == round(200 / 3, 1)
    assert report.repeated_sentences == 0  # the brain drops "Nice." the second time
    assert report.replies_over_30_words == 1  # the paper profile's budget allows about 30 (20 % slack)


def test_cli_json_on_the_embedded_model():
    """The command runs one real conversation and prints its figures as JSON."""
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "eval", "brain", "--json", "--limit", "1",
                           "--set", "conversations", "--model", "embedded"],
                          capture_output=True, text=True, timeout=300, check=True)
    report = json.loads(done.stdout)["conversations"]
    assert report["conversations"] == 1 and report["turns"] == 4 and report["recall_asked"] == 2
    assert {"recall_pct", "recall_held_out_pct", "sentiment_agreement_pct", "mean_words", "replies_over_30_words",
            "repeated_sentences"} <= set(report)
