"""The brain: the paper's single inference (reply + sentiment) with the whole dialogue as history.

Each reply streams: the sentiment event as soon as its value is complete (the
schema puts it first), then the text sentence by sentence, held to the
profile's word budget (see budget.py). Backends are tried in order; one that
fails before saying anything hands over to the next, one that fails mid-reply
has what it said finished. When every backend fails the robot apologises with
the fallback (serious) gesture. respond() never raises.

A reply changes the brain (its exchange goes into the history, text over the
budget is held for the next turn) only when it is used: respond() applies the
changes when its stream ends; speculate() streams a reply whose changes wait
for commit(), so a speculative reply that is thrown away leaves no trace.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import unicodedata
from collections.abc import AsyncGenerator, AsyncIterator, Callable
from dataclasses import dataclass, field
from typing import Any

from botson.brain.base import BackendError, ChatBackend, Message
from botson.brain.budget import OFFER_MORE, WordBudget, asks_for_more, normalised, word_count
from botson.brain.gesture_field import gesture_schema, gesture_tokens, read_gesture
from botson.brain.history import History, approx_tokens
from botson.brain.memory import REMEMBER_SCHEMA, Memory, noted_field, with_note
from botson.brain.parse import parse_reply
from botson.brain.prompt import prompt_messages
from botson.brain.redact import redact
from botson.brain.sentences import split_sentences
from botson.brain.stream import ReplyStream, StreamedSentence, StreamedSentiment
from botson.brain.summary import Summariser
from botson.events import Event, FirstToken, ReplyDone, ReplySentence, SentimentKnown, StageError
from botson.profile import Profile

APOLOGY_TEXT = "Sorry, my brain is not answering right now. Please try again in a moment."
SENTENCE_ENDS = (".", "!", "?", "…", '"', "'", ")")
REPLY_TIMEOUT_S = 30.0
"""Default longest wait for one backend's whole reply, seconds."""
CHARS_PER_TOKEN_MAX = 8
"""A reply longer than this many characters per allowed token ignored max_tokens: it is cut there."""
FOREIGN_NOTE = "reply not in a script the voice reads"


def reply_schema(profile: Profile, remember: bool = False) -> dict[str, Any]:
    """JSON schema with the paper's field names, Sentiment first so the gesture can start early.

    With `remember` and a profile that names a memory field (remember_field), that field
    follows Response: facts the model noted, in the same inference."""
    properties: dict[str, Any] = {"Sentiment": {"type": "string", "enum": profile.sentiment_names}}
    properties.update(gesture_schema(profile))  # {} unless the profile lets the model choose the gesture
    properties["Response"] = {"type": "string"}
    if remember and profile.remember_field:
        properties[profile.remember_field] = REMEMBER_SCHEMA
    return {"type": "object", "properties": properties, "required": list(properties), "additionalProperties": False}


def reply_tokens(profile: Profile) -> int:
    """Tokens a reply may use: room for about three budgets of words, so an overrun can be held."""
    return 40 + 3 * profile.word_budget + gesture_tokens(profile)


def reply_chars_max(profile: Profile) -> int:
    """Longest raw reply read from a model; an endless one (ignoring max_tokens) is cut here."""
    return CHARS_PER_TOKEN_MAX * reply_tokens(profile)


def readable(sentence: str) -> bool:
    """True unless most of the sentence's letters are outside the Latin script (the voices are English)."""
    letters = [ch for ch in sentence if ch.isalpha()]
    latin = sum(unicodedata.name(ch, "").startswith("LATIN") for ch in letters)
    return not letters or 2 * latin >= len(letters)


@dataclass
class _Held:
    """Text kept from an over-long reply, and its sentiment."""

    text: str
    sentiment: str


@dataclass
class _Reply:
    """What one respond() call has already sent out."""

    budget: WordBudget
    sentiment: str | None = None
    first_token: bool = False
    errors: list[str] = field(default_factory=list)
    exchange: tuple[str, str] | None = None
    """(user text, assistant JSON) for the history, once the reply is closed."""
    held_next: _Held | None = None
    """Text the budget held back, offered in the next turn."""
    turn: int = 0
    """The turn this reply answers (an interrupted reply amends its own exchange)."""
    notes: list[str] = field(default_factory=list)
    """What was cut or dropped on the way (for ReplyDone.repaired)."""
    foreign: int = 0
    """Sentences dropped because the voice can't read their script."""
    noted: Any = None
    """The model's memory field (raw), taken into memory with the reply."""

    @property
    def started(self) -> bool:
        """True once a sentence went to the voice: the reply can't start over."""
        return bool(self.budget.spoken)


class Brain:
    """Holds the conversation and asks the backends, in order, for each reply."""

    def __init__(self, profile: Profile, backends: list[ChatBackend],
                 reply_timeout_s: float = REPLY_TIMEOUT_S, memory: str = "conversation") -> None:
        self.profile = profile
        self.backends = backends
        self.reply_timeout_s = reply_timeout_s
        self.history = History()
        self.prompt = prompt_messages(profile.preprompt)
        self._held: _Held | None = None
        self.sight: Callable[[], tuple[bytes | None, str]] | None = None
        """The eyes' (JPEG at the end of the turn, one line about it), when there is a camera."""
        self.vision = False
        """brain.vision: remote models get the image; the embedded model gets the line."""
        self._said: set[str] = set()
        """Sentences (normalised) the robot said earlier in this conversation."""
        self.memory_mode = memory if profile.memory else "off"
        """'conversation', 'participant' or 'off' (always off for a profile with memory = false)."""
        self.memory = Memory()
        self.schema = reply_schema(profile, remember=self.memory_mode != "off")
        self.summariser = Summariser()
        """Folds the oldest turns into a summary, between turns, once they no longer fit."""
        self._keeper: Callable[[list[tuple[str, str]]], None] | None = None
        """Saves the facts after each used reply (participant memory)."""

    def new_conversation(self, facts: list[tuple[str, str]] | None = None,
                         keep: Callable[[list[tuple[str, str]]], None] | None = None) -> None:
        """Start again from the pre-prompt (a button press); a participant's conversation knows their
        `facts` and hands the facts to `keep` after each used reply (brain.memory = "participant")."""
        self.summariser.cancel()
        self.history.clear()
        self._held = None
        self._said = set()
        participant = self.memory_mode == "participant"
        self.memory = Memory(facts or ()) if participant else Memory()
        self._keeper = keep if participant else None

    def messages_for(self, text: str, context_tokens: int = 2048) -> list[Message]:
        """Pre-prompt, as much of the dialogue as fits the context window, the memory note, the new utterance."""
        user: Message = {"role": "user", "content": text}
        note = self.memory.note() if self.memory_mode != "off" and self.profile.memory_note else ""
        if self.history.summary:
            note = f"{note} Earlier in this conversation: {self.history.summary}".strip()
        room = context_tokens - (approx_tokens({"content": note}) if note else 0)
        return with_note(self.history.fit(self.prompt, user, room, reply_tokens(self.profile)), note)

    async def respond(self, text: str, turn: int = 0) -> AsyncIterator[Event]:
        """Events of one reply: FirstToken, SentimentKnown, ReplySentence..., ReplyDone. Never raises.

        The history and the held text change when the stream has ended."""
        reply = _Reply(self.new_budget(), turn=turn)
        async for event in self._respond(text, turn, reply):
            yield event
        self._apply(reply)

    def new_budget(self) -> WordBudget:
        """The word budget of one reply: the profile's limit, and the conversation's sentences not to repeat."""
        return WordBudget(self.profile.word_budget, self.profile.word_budget_slack, frozenset(self._said))

    def speculate(self, text: str, turn: int = 0) -> PendingReply:
        """A reply that changes nothing in the brain until its commit() (a speculative reply)."""
        return PendingReply(self, text, turn)

    def _apply(self, reply: _Reply) -> None:
        """Make a used reply's changes: the exchange into the history, its held text for the next turn."""
        self._held = reply.held_next
        self._said.update(normalised(s) for s in reply.budget.spoken)
        if reply.exchange:
            self.history.add(*reply.exchange, turn=reply.turn)
            if self.memory_mode != "off":
                self.memory.hear(reply.exchange[0])
                self.memory.note_from_model(reply.noted)
                if self._keeper:
                    self._keeper(self.memory.items())
            if self.backends:
                self.summariser.maybe_start(self.backends[0], self.history, self.prompt, reply_tokens(self.profile))

    def note_interrupted(self, turn: int, text: str, spoken: str, sentiment: str) -> None:
        """The person cut this turn's reply: the history keeps only what they heard of it.

        Nothing heard: the exchange is left out (the turn loop answers these words with the next ones)."""
        self._held = None
        if not spoken:
            self.history.drop_turn(turn)
            return
        self.history.amend_or_add(turn, text, json.dumps({"Sentiment": sentiment, "Response": spoken}))

    async def _respond(self, text: str, turn: int, reply: _Reply) -> AsyncIterator[Event]:
        """The events of one reply; what it would change in the brain is written into reply only."""
        self.summariser.cancel()  # the model is needed now; the summary is tried again after this reply
        held = self._held
        if held and asks_for_more(text):
            for event in self._continue(text, held, reply, turn):
                yield event
            return
        answer = self.memory.answer(text) if self.memory_mode != "off" else ""
        if answer:
            for event in self._from_memory(text, answer, reply, turn):
                yield event
            return
        for backend in self.backends:
            reader = ReplyStream(self.profile)
            try:
                async for event in self._stream_one(backend, text, reader, reply, turn):
                    yield event
            except Exception as exc:  # noqa: BLE001 - any backend failure hands over, never breaks the turn
                message = redact(f"{backend.name}: {_describe(exc)}")
                reply.errors.append(message)
                yield StageError(turn=turn, stage="brain", message=message)
                if not reply.started:
                    continue
            finished = self._finish(text, reader, reply, backend.name, turn)
            if not reply.started and reply.foreign:
                message = f"{backend.name}: {FOREIGN_NOTE}"
                reply.errors.append(message)
                yield StageError(turn=turn, stage="brain", message=message)
                continue
            for event in finished:
                yield event
            return
        for event in self._apology(reply, turn):
            yield event

    async def _deltas(self, backend: ChatBackend, messages: list[Message]) -> AsyncGenerator[str, None]:
        """The backend's deltas, cut off with a BackendError when the reply takes too long."""
        stream = backend.stream(messages, self.schema, reply_tokens(self.profile))
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.reply_timeout_s
        try:
            while True:
                try:
                    delta = await asyncio.wait_for(anext(stream), max(deadline - loop.time(), 0.001))
                except StopAsyncIteration:
                    return
                except TimeoutError:
                    raise BackendError(f"no complete reply within {self.reply_timeout_s:g} s",
                                       transient=True) from None
                yield delta
        finally:
            with contextlib.suppress(Exception):
                await stream.aclose()  # type: ignore[attr-defined]

    async def _stream_one(self, backend: ChatBackend, text: str, reader: ReplyStream, reply: _Reply,
                          turn: int) -> AsyncIterator[Event]:
        """Stream one backend's reply as events."""
        messages = self._with_sight(self.messages_for(text, backend.context_tokens), backend)
        async with contextlib.aclosing(self._deltas(backend, messages)) as deltas:
            async for delta in deltas:
                if not reply.first_token:
                    reply.first_token = True
                    yield FirstToken(turn=turn)
                for item in reader.feed(delta):
                    for event in self._emit(item, reply, turn):
                        yield event
                if word_count(reply.budget.held_text) >= self.profile.word_budget:
                    return  # enough held for the next turn: stop the model rather than wait
                if len(reader.raw) > reply_chars_max(self.profile):
                    reply.notes.append(f"cut at {len(reader.raw)} characters (the model ignored max_tokens)")
                    return

    def _with_sight(self, messages: list[Message], backend: ChatBackend) -> list[Message]:
        """What the camera saw, added to this request only (never to the history)."""
        if self.sight is None:
            return messages
        from botson.eyes.vision import with_sight

        jpeg, line = self.sight()
        return with_sight(messages, jpeg, line, self.vision and not backend.name.startswith("embedded"))

    def _emit(self, item: Any, reply: _Reply, turn: int) -> list[Event]:
        """Events for one streamed item: the sentiment once, sentences within the budget."""
        if isinstance(item, StreamedSentiment):
            if reply.sentiment is not None:
                return []
            reply.sentiment = item.name
            return [SentimentKnown(turn=turn, sentiment=item.name, gesture=item.gesture)]
        return self._emit_sentence(item.text, reply, turn)

    def _finish(self, text: str, reader: ReplyStream, reply: _Reply, model: str, turn: int) -> list[Event]:
        """Whatever the stream did not already say, then ReplyDone; remember the exchange."""
        out: list[Event] = []
        dropped: list[str] = []
        for item in reader.finish():  # the stream stopped inside the Response text
            if reply.started and isinstance(item, StreamedSentence) and not item.text.endswith(SENTENCE_ENDS):
                dropped = ["unfinished sentence dropped"]
                continue
            out += self._emit(item, reply, turn)
        parsed = parse_reply(reader.raw, self.profile)
        if self.profile.remember_field in self.schema["properties"]:
            reply.noted = noted_field(reader.raw, self.profile.remember_field)
        if reply.sentiment is None:
            chosen = (read_gesture(reader.raw) or "") if self.profile.gesture_field else ""
            out += self._emit(StreamedSentiment(reader.sentiment or parsed.sentiment, chosen), reply, turn)
        if not reply.started:
            for sentence in split_sentences(parsed.response):
                out += self._emit_sentence(sentence, reply, turn)
        if not reply.started and not reply.foreign:  # all said in an earlier reply: say the first again, not nothing
            spoken = reply.budget.take((split_sentences(parsed.response) or [parsed.response])[0], force=True)
            out += [ReplySentence(turn=turn, text=spoken)] if spoken else []
        repeats = [f"{reply.budget.repeats} repeated sentences dropped"] if reply.budget.repeats else []
        if reply.budget.repeated_clauses:
            repeats.append(f"{reply.budget.repeated_clauses} repeated clauses dropped")
        repaired = [*parsed.repaired, *dropped, *repeats, *reply.notes,
                    *([f"{reply.foreign} sentences dropped: {FOREIGN_NOTE}"] if reply.foreign else []),
                    *self._hold(reply),
                    *(["backend failed: " + e for e in reply.errors])]
        return [*out, *self._close(text, reply, repaired, reader.raw, model, turn)]

    def _emit_sentence(self, sentence: str, reply: _Reply, turn: int) -> list[Event]:
        """A sentence through the budget (none the voice cannot read)."""
        if not readable(sentence):
            reply.foreign += 1
            return []
        spoken = reply.budget.take(sentence)
        return [ReplySentence(turn=turn, text=spoken)] if spoken else []

    def _hold(self, reply: _Reply) -> list[str]:
        """Note what the budget held for the next turn (applied with the reply); the note for ReplyDone.repaired."""
        if not reply.budget.held:
            return []
        reply.held_next = _Held(reply.budget.held_text, reply.sentiment or self.profile.fallback_sentiment)
        return [f"held {word_count(reply.held_next.text)} words for the next turn"]

    def _close(self, text: str, reply: _Reply, repaired: list[str], raw: str, model: str,
               turn: int) -> list[Event]:
        """The offer to go on (when text is held) and ReplyDone; the exchange is noted for the history."""
        spoken = " ".join(reply.budget.spoken)
        sentiment = reply.sentiment or self.profile.fallback_sentiment
        reply.exchange = (text, json.dumps({"Sentiment": sentiment, "Response": spoken}))
        out: list[Event] = []
        said = spoken
        if reply.held_next:
            out.append(ReplySentence(turn=turn, text=OFFER_MORE))
            said = f"{spoken} {OFFER_MORE}"
        out.append(ReplyDone(turn=turn, text=said, sentiment=sentiment, repaired=repaired, raw=raw, model=model))
        return out

    def _continue(self, text: str, held: _Held, reply: _Reply, turn: int) -> list[Event]:
        """The person asked for more: the held text is this reply, with no model call."""
        out: list[Event] = [FirstToken(turn=turn)]
        out += self._emit(StreamedSentiment(held.sentiment), reply, turn)
        for sentence in split_sentences(held.text):
            out += self._emit_sentence(sentence, reply, turn)
        repaired = ["continued the held reply", *self._hold(reply)]
        return out + self._close(text, reply, repaired, held.text, "held", turn)

    def _from_memory(self, text: str, answer: str, reply: _Reply, turn: int) -> list[Event]:
        """The person asked back for a fact memory holds: memory answers, with no model call."""
        out: list[Event] = [FirstToken(turn=turn)]
        out += self._emit(StreamedSentiment(self.profile.fallback_sentiment), reply, turn)
        spoken = reply.budget.take(answer, force=True)  # asked twice, it is answered twice
        out += [ReplySentence(turn=turn, text=spoken)] if spoken else []
        return out + self._close(text, reply, ["answered from memory"], answer, "memory", turn)

    def _apology(self, reply: _Reply, turn: int) -> list[Event]:
        """Last resort when every backend failed: a spoken apology with the serious gesture."""
        sentiment = self.profile.fallback_sentiment
        out: list[Event] = []
        if reply.sentiment is None:
            out.append(SentimentKnown(turn=turn, sentiment=sentiment))
        sentiment = reply.sentiment or sentiment
        return [*out, ReplySentence(turn=turn, text=APOLOGY_TEXT),
                ReplyDone(turn=turn, text=APOLOGY_TEXT, sentiment=sentiment, model="apology",
                          repaired=["all backends failed", *reply.errors])]


class PendingReply:
    """A reply streamed without touching the brain: commit() makes its changes, abort() stops it.

    Used for the speculative reply during the end silence: the stream may be
    committed before or after it has ended; the changes are made once both
    have happened. A reply never committed leaves the history and held text as they were.
    """

    def __init__(self, brain: Brain, text: str, turn: int) -> None:
        self.brain, self.text, self.turn = brain, text, turn
        self._reply = _Reply(brain.new_budget(), turn=turn)
        self._ended = False
        self._committed = False
        self._applied = False
        self.events: AsyncGenerator[Event, None] = self._stream()
        """The reply's events (as Brain.respond yields them)."""

    async def _stream(self) -> AsyncGenerator[Event, None]:
        """The brain's events; the changes are made at the end if the reply was committed."""
        async for event in self.brain._respond(self.text, self.turn, self._reply):
            yield event
        self._ended = True
        self._apply_if_ready()

    def commit(self) -> None:
        """Use this reply: its exchange and held text go into the brain once its stream has ended."""
        self._committed = True
        self._apply_if_ready()

    async def abort(self) -> None:
        """Throw the reply away: close its stream (which closes the backend's) and change nothing."""
        self._committed = False
        with contextlib.suppress(Exception):
            await self.events.aclose()

    def _apply_if_ready(self) -> None:
        """Make the changes once, when the reply is both committed and complete."""
        if self._committed and self._ended and not self._applied:
            self._applied = True
            self.brain._apply(self._reply)


def _describe(exc: BaseException) -> str:
    """One line for a failure: the BackendError's message, or the exception's type and text."""
    if isinstance(exc, BackendError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}".splitlines()[0]
