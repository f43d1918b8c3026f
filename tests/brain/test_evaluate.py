"""`botson eval brain`: the set, the figures, and the command on the real embedded model."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter

from botson.brain.brain import Brain
from botson.brain.evaluate import evaluate, load_cases
from botson.brain.scripted import ScriptedBackend
from botson.profile import load_profile


def test_set_covers_the_study():
    """At least 30 utterances, every sentiment, crossword help as in the paper's study."""
    cases = load_cases()
    assert len(cases) >= 30
    assert set(Counter(c.sentiment for c in cases)) == set(load_profile("paper").sentiment_names)
    assert sum(c.topic == "crossword" for c in cases) >= 3


async def test_figures_from_scripted_replies():
    """Agreement, validity and words are computed from what the brain said."""
    cases = load_cases()[:2]  # two greetings
    backend = ScriptedBackend().say('{"Sentiment": "greeting", "Response": "Hello there, friend!"}').say(
        "```json\n{\"Sentiment\": \"happy\", \"Response\": \"Hi!\"}\n```")
    report = await evaluate(Brain(load_profile("botson"), [backend], reply_format="json"), cases, "scripted")
    assert report.cases == 2 and report.sentiment_agreement_pct == 50.0 and report.json_valid_pct == 50.0
    assert report.mean_words == 2.0 and report.median_first_token_ms is not None
    tagged = ScriptedBackend().say("greeting|Hello there, friend!").say('{"Sentiment": "greeting", "Response": "Hi!"}')
    report = await evaluate(Brain(load_profile("botson"), [tagged], reply_format="tagged"), cases, "scripted")
    assert (report.reply_format, report.json_valid_pct, report.sentiment_agreement_pct) == ("tagged", 50.0, 100.0)


def test_cli_json_on_the_embedded_model():
    """The command runs the real model and prints the report as JSON."""
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "eval", "brain", "--json", "--limit", "3",
                           "--set", "utterances",
                           "--model", "embedded"], capture_output=True, text=True, timeout=240, check=True)
    report = json.loads(done.stdout)
    assert report["cases"] == 3 and report["profile"] == "botson"
    assert set(report) >= {"json_valid_pct", "sentiment_agreement_pct", "mean_words", "median_first_token_ms",
                           "total_s"}
    assert all(r["reply"].strip() for r in report["results"])
