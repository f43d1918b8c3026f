"""The reply parser: a corpus of real-looking malformed replies, and properties that always hold."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from botson.brain.parse import EMPTY_REPLY_TEXT, is_clean_json, parse_reply
from botson.brain.speakable import has_words
from botson.profile import load_profile

CORPUS = json.loads((Path(__file__).parent / "corpus" / "replies.json").read_text(encoding="utf-8"))
PROFILES = {name: load_profile(name) for name in ("paper", "botson")}


def test_corpus_is_big_enough():
    """The issue asks for at least 40 malformed replies."""
    assert len(CORPUS) >= 40


@pytest.mark.parametrize("case", CORPUS, ids=[c["note"] for c in CORPUS])
def test_corpus_reply(case):
    """Each corpus reply parses to the expected text and sentiment, noting the expected repairs."""
    parsed = parse_reply(case["raw"], PROFILES[case["profile"]])
    assert parsed.response == case["response"]
    assert parsed.sentiment == case["sentiment"]
    assert set(case["repaired"]) <= set(parsed.repaired), parsed.repaired


def test_clean_reply_has_no_repairs():
    """A reply in exactly the asked format is not 'repaired'."""
    parsed = parse_reply('{"Response": "Hi!", "Sentiment": "a"}', PROFILES["paper"])
    assert parsed.repaired == []


def test_is_clean_json():
    """JSON validity before repair: one object with both fields."""
    assert is_clean_json('{"Sentiment": "b", "Response": "Yes"}')
    assert not is_clean_json('```json\n{"Sentiment": "b", "Response": "Yes"}\n```')
    assert not is_clean_json('{"Response": "Yes"}')


def _assert_safe(parsed, profile):
    """The invariants every parse must keep."""
    assert parsed.sentiment in profile.sentiment_names
    assert parsed.response.strip()
    assert has_words(parsed.response)
    assert not any(ch in parsed.response for ch in "{}`*#")
    assert isinstance(parsed.repaired, list)


json_like = st.builds(
    lambda r, s, order, wrap: wrap.replace("@", json.dumps({"Response": r, "Sentiment": s} if order else {"Sentiment": s, "Response": r}), 1),
    st.text(max_size=80), st.text(max_size=12), st.booleans(),
    st.sampled_from(["@", "```json\n@\n```", "Sure: @ ok", "@}", "{@", "'@'", "@ c"]),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=st.one_of(st.text(max_size=300), json_like), name=st.sampled_from(sorted(PROFILES)))
def test_never_raises_and_always_safe(raw, name):
    """Any input gives a speakable reply and one of the profile's sentiments."""
    _assert_safe(parse_reply(raw, PROFILES[name]), PROFILES[name])


@settings(max_examples=150, deadline=None)
@given(text=st.text(alphabet=st.characters(categories=("L", "N", "Zs")), min_size=1, max_size=60),
       letter=st.sampled_from("abcde"))
def test_letter_round_trip(text, letter):
    """A well-formed paper reply keeps its sentiment, whatever the text."""
    profile = PROFILES["paper"]
    parsed = parse_reply(json.dumps({"Response": text, "Sentiment": letter}), profile)
    expected = profile.sentiment(letter)
    assert expected is not None and parsed.sentiment == expected.name
    _assert_safe(parsed, profile)


@settings(max_examples=100, deadline=None)
@given(raw=st.recursive(st.text(max_size=10), lambda kids: st.lists(kids, max_size=4).map(
    lambda items: "{" + ",".join(f'"k{i}": {json.dumps(v)}' for i, v in enumerate(items)) + "}"), max_leaves=20))
def test_nested_objects_are_safe(raw):
    """Deeply nested or odd objects never break the parser."""
    _assert_safe(parse_reply(raw, PROFILES["botson"]), PROFILES["botson"])


def test_huge_nesting_does_not_raise():
    """Pathological nesting falls back to the apology text rather than raising."""
    parsed = parse_reply("{" * 5000 + "}" * 5000, PROFILES["paper"])
    assert parsed.response == EMPTY_REPLY_TEXT


def test_cli_parse_reads_stdin():
    """`botson brain parse` prints {response, sentiment, repaired} for a raw reply on stdin."""
    raw = 'Here you go: {"response": "See you soon! a"}'
    done = subprocess.run([sys.executable, "-m", "botson.cli.main", "brain", "parse", "--profile", "paper"],
                          input=raw, capture_output=True, text=True, timeout=60, check=True)
    out = json.loads(done.stdout)
    assert out["response"] == "See you soon!"
    assert out["sentiment"] == "greeting"
    assert "prose around json" in out["repaired"]
