"""Turn what a model streams (or what needs no model) into the reply's events, through the word budget.

The sentiment goes out once, sentences within the budget and in a script the
voice reads, then ReplyDone with what was repaired on the way. Replies that
need no model call live here too: the held rest of an over-long reply, an
answer from memory, the apology when every backend failed.
"""

from __future__ import annotations

import unicodedata
from typing import Any

from botson.brain.budget import word_count
from botson.brain.gesture_field import read_gesture
from botson.brain.memory import noted_field
from botson.brain.parse import parse_reply
from botson.brain.repeats import said_afresh, sentence_key
from botson.brain.reply_schema import reply_json
from botson.brain.reply_state import HeldText, ReplyState
from botson.brain.sentences import split_sentences
from botson.brain.stream import ReplyStream, StreamedSentence, StreamedSentiment
from botson.events import Event, FirstToken, ReplyDone, ReplySentence, SentimentKnown
from botson.profile import Profile

APOLOGY_TEXT = "Sorry, my brain is not answering right now. Please try again in a moment."
LOST_THREAD = "Sorry, I lost my thread."
"""Closes a first clause the voice said when the rest of its sentence never came (the stream was cut)."""
SENTENCE_ENDS = (".", "!", "?", "…", '"', "'", ")")
FOREIGN_NOTE = "reply not in a script the voice reads"
FRESH_LINES = {
    "greeting": ("Hello again!", "It's nice to talk with you.", "Good to see you."),
    "happy": ("That sounds lovely!", "How nice!", "Tell me more about it."),
    "sad": ("That sounds hard.", "I'm here with you.", "Do you want to talk about it?"),
    "serious": ("I see.", "Tell me more.", "Go on, I'm listening."),
    "dance": ("Let's dance!", "Here come my moves!", "Dancing time!"),
}
"""Said when every sentence a small model gave was said before in the conversation (it loops), by sentiment;
the model's first sentence is said again only when all of these were used."""


def _unfinished(item: StreamedSentiment | StreamedSentence, reader: ReplyStream) -> bool:
    """True for a last piece the stream cut before its sentence ended: a JSON Response left open, or a tagged
    text whose stream was cut short (max_tokens; the tagged form has no closing mark to tell)."""
    if not isinstance(item, StreamedSentence) or item.text.endswith(SENTENCE_ENDS):
        return False
    return not reader.tagged or reader.cut_short


def readable(sentence: str) -> bool:
    """True unless most of the sentence's letters are outside the Latin script (the voices are English)."""
    letters = [ch for ch in sentence if ch.isalpha()]
    latin = sum(unicodedata.name(ch, "").startswith("LATIN") for ch in letters)
    return not letters or 2 * latin >= len(letters)


class ReplyEvents:
    """Makes one profile's reply events; what a reply would change is written into its ReplyState."""

    def __init__(self, profile: Profile, schema: dict[str, Any]) -> None:
        self.profile = profile
        self.schema = schema

    def emit(self, item: Any, reply: ReplyState, turn: int) -> list[Event]:
        """Events for one streamed item: the sentiment once, sentences within the budget."""
        if isinstance(item, StreamedSentiment):
            if reply.sentiment is not None:
                return []
            reply.sentiment = item.name
            return [SentimentKnown(turn=turn, sentiment=item.name, gesture=item.gesture)]
        return self.emit_sentence(item.text, reply, turn, item.clause)

    def emit_sentence(self, sentence: str, reply: ReplyState, turn: int, clause: bool = False) -> list[Event]:
        """A sentence (or a first clause) through the budget (none the voice cannot read)."""
        if not readable(sentence):
            reply.foreign += 1
            return []
        spoken = reply.budget.take(sentence, clause=clause)
        return [ReplySentence(turn=turn, text=spoken)] if spoken else []

    def finish(self, text: str, reader: ReplyStream, reply: ReplyState, model: str, turn: int) -> list[Event]:
        """Whatever the stream did not already say, then ReplyDone; the exchange is noted for the history."""
        out: list[Event] = []
        dropped: list[str] = []
        for item in reader.finish():  # the stream stopped inside the Response text (a tagged text ends there)
            cut = _unfinished(item, reader)
            if reply.started and cut:
                dropped = ["unfinished sentence dropped"]
                continue
            out += self.emit(item, reply, turn)
        parsed = parse_reply(reader.raw, self.profile)
        if self.profile.remember_field in self.schema["properties"]:
            reply.noted = noted_field(reader.raw, self.profile.remember_field)
        if reply.sentiment is None:
            chosen = (read_gesture(reader.raw) or "") if self.profile.gesture_field else ""
            out += self.emit(StreamedSentiment(reader.sentiment or parsed.sentiment, chosen), reply, turn)
        waiting, reply.budget.waiting_clause = reply.budget.waiting_clause, ""
        if waiting and not reply.started:  # a clause said before, and nothing of its sentence came after it
            out += self.emit_sentence(waiting, reply, turn)
        if not reply.started:
            for sentence in split_sentences(parsed.response):
                out += self.emit_sentence(sentence, reply, turn)
        out += self._closed_clause(reply, turn)
        if not reply.started and not reply.foreign:  # all said in a recent reply: something fresh
            out += self._said_anew(split_sentences(parsed.response) or [parsed.response], reply, turn)
        return [*out, *self.close(text, reply, [*parsed.repaired, *dropped, *self._repairs(reply)], reader.raw,
                                  model, turn)]

    def _closed_clause(self, reply: ReplyState, turn: int) -> list[Event]:
        """A first clause was said and the rest of its sentence never came: a short sentence closes it.

        A clause left alone (its rest only looped it, the later sentences were repeats: "I'm sorry,")
        gets a fresh acknowledgement, so the reply does not end on a comma's rising tune."""
        budget = reply.budget
        if budget.open_clause:
            reply.notes.append("closed a first clause whose sentence was cut")
            closing = APOLOGY_TEXT if reply.errors else LOST_THREAD
            return [ReplySentence(turn=turn, text=budget.close_clause(closing))]
        line = self._fresh(reply) if budget.first_clause and budget.spoken == [budget.first_clause] else ""
        spoken = budget.take(line) if line else None
        reply.notes += ["closed a lone first clause with a fresh line"] if spoken else []
        return [ReplySentence(turn=turn, text=spoken)] if spoken else []

    def _said_anew(self, sentences: list[str], reply: ReplyState, turn: int) -> list[Event]:
        """Every sentence was said recently: a fresh acknowledgement, or (a question asked twice) the first said
        again in new words ("As I said, ..."); the very same sentence only when all of those were said too."""
        first = sentences[0]
        answer_again = reply.asked_again and reply.sentiment != "greeting"  # asked twice, answered twice
        fresh = "" if answer_again else self._fresh(reply)
        again = fresh or said_afresh(first, reply.budget.said_before)
        spoken = reply.budget.take(again or first, force=not again)
        reply.notes += ["said a fresh acknowledgement instead of a repeat"] if fresh and spoken else []
        reply.notes += ["said a sentence again in new words"] if spoken and not fresh and again != first else []
        return [ReplySentence(turn=turn, text=spoken)] if spoken else []

    def _fresh(self, reply: ReplyState) -> str:
        """A short acknowledgement fitting the sentiment that the conversation has not said yet ('' if none is left)."""
        sentiment = reply.sentiment or self.profile.fallback_sentiment
        for line in FRESH_LINES.get(sentiment, FRESH_LINES["serious"]):
            if sentence_key(line) not in reply.budget.said_before:
                return line
        return ""

    def _repairs(self, reply: ReplyState) -> list[str]:
        """What the budget and the checks dropped or held, and the backends that failed, for ReplyDone.repaired."""
        repeats = [f"{reply.budget.repeats} repeated sentences dropped"] if reply.budget.repeats else []
        if reply.budget.repeated_clauses:
            repeats.append(f"{reply.budget.repeated_clauses} repeated clauses dropped")
        return [*repeats, *reply.notes,
                *([f"{reply.foreign} sentences dropped: {FOREIGN_NOTE}"] if reply.foreign else []),
                *self.hold(reply), *(["backend failed: " + e for e in reply.errors])]

    def hold(self, reply: ReplyState) -> list[str]:
        """Note what the budget held for the next turn (applied with the reply); the note for ReplyDone.repaired."""
        if not reply.budget.held:
            return []
        reply.held_next = HeldText(reply.budget.held_text, reply.sentiment or self.profile.fallback_sentiment)
        return [f"held {word_count(reply.held_next.text)} words for the next turn"]

    def close(self, text: str, reply: ReplyState, repaired: list[str], raw: str, model: str,
              turn: int) -> list[Event]:
        """The offer to go on (when text is held) and ReplyDone; the exchange is noted for the history."""
        spoken = " ".join(reply.budget.spoken)
        sentiment = reply.sentiment or self.profile.fallback_sentiment
        reply.exchange = (text, reply_json(sentiment, spoken))
        out: list[Event] = []
        said = spoken
        if reply.held_next:
            reply.offer = reply.budget.offer()
            out.append(ReplySentence(turn=turn, text=reply.offer))
            said = f"{spoken} {reply.offer}"
        out.append(ReplyDone(turn=turn, text=said, sentiment=sentiment, repaired=repaired, raw=raw, model=model))
        return out

    def continued(self, text: str, held: HeldText, reply: ReplyState, turn: int) -> list[Event]:
        """The person asked for more: the held text is this reply, with no model call."""
        out: list[Event] = [FirstToken(turn=turn)]
        out += self.emit(StreamedSentiment(held.sentiment), reply, turn)
        for sentence in split_sentences(held.text):
            out += self.emit_sentence(sentence, reply, turn)
        repaired = ["continued the held reply", *self.hold(reply)]
        return out + self.close(text, reply, repaired, held.text, "held", turn)

    def from_memory(self, text: str, answer: str, reply: ReplyState, turn: int) -> list[Event]:
        """The person asked back for a fact memory holds: memory answers, with no model call."""
        out: list[Event] = [FirstToken(turn=turn)]
        out += self.emit(StreamedSentiment(self.profile.fallback_sentiment), reply, turn)
        again = said_afresh(answer, reply.budget.said_before)  # asked twice, answered twice in new words
        spoken = reply.budget.take(again or answer, force=not again)
        out += [ReplySentence(turn=turn, text=spoken)] if spoken else []
        return out + self.close(text, reply, ["answered from memory"], answer, "memory", turn)

    def apology(self, reply: ReplyState, turn: int) -> list[Event]:
        """Last resort when every backend failed: a spoken apology with the serious gesture."""
        sentiment = self.profile.fallback_sentiment
        out: list[Event] = []
        if reply.sentiment is None:
            out.append(SentimentKnown(turn=turn, sentiment=sentiment))
        sentiment = reply.sentiment or sentiment
        return [*out, ReplySentence(turn=turn, text=APOLOGY_TEXT),
                ReplyDone(turn=turn, text=APOLOGY_TEXT, sentiment=sentiment, model="apology",
                          repaired=["all backends failed", *reply.errors])]
