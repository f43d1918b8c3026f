"""Reading a reply while it streams: sentiment as soon as known, sentences as they complete."""

from __future__ import annotations

import pytest

from botson.brain.stream import ReplyStream, StreamedSentence, StreamedSentiment, decode_partial
from botson.profile import load_profile

PAPER = load_profile("paper")


def _feed(raw: str, chunk: int = 3) -> list[tuple[int, object]]:
    """(characters fed so far, item) for every item the stream gave, plus the end-of-stream items."""
    reader = ReplyStream(PAPER)
    items: list[tuple[int, object]] = []
    for start in range(0, len(raw), chunk):
        items += [(start + chunk, item) for item in reader.feed(raw[start:start + chunk])]
    items += [(len(raw), item) for item in reader.finish()]
    return items


def test_sentiment_first_is_known_before_the_text():
    """With Sentiment first, the gesture can start before any text arrives."""
    raw = '{"Sentiment": "happy", "Response": "That is wonderful news. Tell me more about it!"}'
    items = _feed(raw)
    assert isinstance(items[0][1], StreamedSentiment) and items[0][1].name == "happy"
    assert items[0][0] < raw.index("That")
    assert [i.text for _, i in items if isinstance(i, StreamedSentence)] == [
        "That is wonderful news.", "Tell me more about it!"]


def test_first_sentence_comes_before_the_reply_ends():
    """The voice can start on sentence one while the model is still writing sentence two."""
    raw = '{"Sentiment": "d", "Response": "Four across is apple. Seven down could be river, I think."}'
    sentences = [(at, i) for at, i in _feed(raw) if isinstance(i, StreamedSentence)]
    assert sentences[0][1].text == "Four across is apple."
    assert sentences[0][0] < raw.index("could")


def test_sentiment_last_still_found():
    """The paper's order (Response first) streams sentences, then the sentiment."""
    items = _feed('{"Response": "Hello there, my friend! Nice to see you.", "Sentiment": "a"}')
    kinds = [type(i).__name__ for _, i in items]
    assert kinds == ["StreamedSentence", "StreamedSentence", "StreamedSentiment"]
    assert items[-1][1] == StreamedSentiment("greeting")


def test_glued_letter_is_not_spoken():
    """'... see you! a' speaks 'see you!' and gives the letter as the sentiment."""
    reader = ReplyStream(PAPER)
    out = reader.feed('{"Response": "It was lovely talking with you, see you! a"}')
    assert [i.text for i in out if isinstance(i, StreamedSentence)] == ["It was lovely talking with you, see you!"]
    assert reader.sentiment == "greeting"


def test_escapes_and_markup_are_cleaned():
    """Escaped quotes, newlines and bold markers come out speakable."""
    out = ReplyStream(PAPER).feed('{"Response": "He said \\"hi\\" to **you**.\\nNice!", "Sentiment": "b"}')
    assert [i.text for i in out if isinstance(i, StreamedSentence)] == ['He said "hi" to you.', "Nice!"]


def test_nested_json_is_left_to_the_final_parse():
    """A Response holding JSON is not read aloud piece by piece."""
    out = ReplyStream(PAPER).feed('{"Response": "{\\"Response\\": \\"Hi!\\"}", "Sentiment": "a"}')
    assert not [i for i in out if isinstance(i, StreamedSentence)]


def test_cut_off_reply_flushes_its_last_words():
    """A reply cut off mid-string still gives its text at the end of the stream."""
    items = _feed('{"Sentiment": "serious", "Response": "The capital of Peru is Lima')
    assert items[-1][1] == StreamedSentence("The capital of Peru is Lima")


def test_single_quoted_reply_streams():
    """Single-quoted JSON from a sloppy model still streams."""
    out = ReplyStream(PAPER).feed("{'Sentiment': 'sad', 'Response': 'I am sorry to hear that.'}")
    assert StreamedSentiment("sad") in out and StreamedSentence("I am sorry to hear that.") in out


@pytest.mark.parametrize(("body", "expected"), [
    ('abc"', ("abc", True)), ("ab\\", ("ab", False)), ('a\\u00e9b"', ("aéb", True)), ("a\\u00", ("a", False)),
])
def test_decode_partial(body, expected):
    """Partial JSON strings decode up to what has arrived."""
    assert decode_partial(body) == expected


def test_the_first_clause_goes_to_the_voice_before_its_sentence_ends() -> None:
    from botson.brain.sentences import SentenceSplitter

    streamed = SentenceSplitter(first_clause_chars=9)
    assert streamed.feed("Hello there Sam") == []  # the clause may still go on
    assert streamed.feed(",") == ["Hello there Sam,"], "a comma after a word ends the clause: no wait for the next token"
    assert streamed.feed(" nice to meet you. And") == ["nice to meet you."]
    pieces = SentenceSplitter(first_clause_chars=12)
    assert pieces.feed("The tallest mountain, at 8,849 metres") == ["The tallest mountain,"]
    assert pieces.feed(" high, is Everest. It") == ["at 8,849 metres high, is Everest."], "only the first clause"
    whole = SentenceSplitter(first_clause_chars=12)
    assert whole.feed("The tallest mountain, Everest, is high. It") == ["The tallest mountain, Everest, is high."]
    short = SentenceSplitter(first_clause_chars=12)
    assert short.feed("Oh, I see what you mean. Yes.") == ["Oh, I see what you mean."], "too short a clause waits"
    assert SentenceSplitter().feed("Hello Sam, nice to meet you. And") == ["Hello Sam, nice to meet you."]


def test_a_sentence_goes_out_on_its_end_mark_unless_the_next_token_could_change_it() -> None:
    """'!' or '?' after a letter and '.' after a word end a sentence at once; a number, an abbreviation or a
    comma after a digit wait for the next token."""
    from botson.brain.sentences import SentenceSplitter

    now = SentenceSplitter()
    assert now.feed("You are very welcome!") == ["You are very welcome!"]
    assert now.feed(" Is that right?") == ["Is that right?"]
    assert now.feed(" I think it is.") == ["I think it is."]
    waits = SentenceSplitter()
    assert waits.feed("It is about 3.") == [] and waits.feed("5 metres tall. It") == ["It is about 3.5 metres tall."]
    assert waits.feed(" was seen by Dr.") == [] and waits.feed(" Lee. And") == ["It was seen by Dr. Lee."]
    assert waits.feed(" Oh.") == [], "shorter than a sentence: joined to the next"
    number = SentenceSplitter(first_clause_chars=3)
    assert number.feed("About 8,") == [] and number.feed("849 metres, the") == ["About 8,849 metres,"]


def test_a_short_first_sentence_starts_the_voice_like_a_first_clause() -> None:
    """'Goodbye!' goes alone when it opens a reply (botson's first_clause_chars); later short ones are joined."""
    from botson.brain.sentences import SentenceSplitter

    first = SentenceSplitter(first_clause_chars=3)
    assert first.feed("Goodbye!") == ["Goodbye!"]
    assert first.feed(" It was lovely. Oh. Come back soon. And") == ["It was lovely.", "Oh. Come back soon."]
    assert SentenceSplitter().feed("Goodbye! It was lovely. And") == ["Goodbye! It was lovely."], "paper: joined"


def test_a_word_ending_like_an_abbreviation_still_ends_its_sentence() -> None:
    from botson.brain.sentences import split_sentences

    assert split_sentences("You came first. Well done! Ask Dr. Lee at St. Mary's. Bye.") == [
        "You came first.", "Well done! Ask Dr. Lee at St. Mary's.", "Bye."]
    assert split_sentences("That is the best. I like items. Thanks a lot.") == [
        "That is the best.", "I like items.", "Thanks a lot."]


def test_the_botson_voice_starts_on_a_first_interjection() -> None:
    """botson's first_clause_chars: "Oh," goes to piper while the rest of the sentence is still streaming."""
    reader = ReplyStream(load_profile("botson"))
    raw = '{"Sentiment":"dance","Response":"Oh, I love to dance! Watch my feet."}'
    pieces = [(start, item.text) for start in range(0, len(raw), 4)
              for item in reader.feed(raw[start:start + 4]) if isinstance(item, StreamedSentence)]
    pieces += [(len(raw), item.text) for item in reader.finish() if isinstance(item, StreamedSentence)]
    assert [text for _, text in pieces] == ["Oh,", "I love to dance!", "Watch my feet."]
    assert pieces[0][0] < raw.index("love")
    whole = [i.text for i in ReplyStream(PAPER).feed(raw) if isinstance(i, StreamedSentence)]
    assert whole[0] == "Oh, I love to dance!", "the paper's profile waits for the whole sentence"
    streamed = ReplyStream(load_profile("botson"))
    said = [i.text for i in streamed.feed('{"Sentiment":"serious","Response":"Mount Everest is tall, the') +
            streamed.feed(" highest. And") if isinstance(i, StreamedSentence)]
    assert said == ["Mount Everest is tall,", "the highest."], "the clause keeps its comma: piper's continuing tune"
