"""The brain: the paper's single inference (reply + sentiment) with the whole dialogue as history.

Each reply streams: the sentiment event as soon as it is known (the tagged
form and the schema put it first), then the text sentence by sentence, held to the
profile's word budget (see budget.py; the events are made in reply_events.py).
Backends are tried in order; one that fails before saying anything hands over
to the next, one that fails mid-reply has what it said finished. When every
backend fails the robot apologises with the fallback (serious) gesture.
respond() never raises.

A reply changes the brain (its exchange goes into the history, text over the
budget is held for the next turn, facts into memory) only when it is used:
respond() applies the changes when its stream ends; speculate() streams a reply
whose changes wait for commit() (pending.py), so a speculative reply that is
thrown away leaves no trace.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncGenerator, AsyncIterator, Callable
from typing import Any, cast

from botson.brain.base import BackendError, ChatBackend, GrammarBackend, Message
from botson.brain.budget import WordBudget, asks_for_more, word_count
from botson.brain.discover import is_small_model
from botson.brain.history import CUT_REPLIES, History, approx_tokens, cut_marked
from botson.brain.memory import Memory, with_note
from botson.brain.pending import PendingReply
from botson.brain.prompt import prompt_messages, split_preprompt
from botson.brain.redact import redact
from botson.brain.repeats import RecentSentences, sentence_key
from botson.brain.reply_events import APOLOGY_TEXT, FOREIGN_NOTE, ReplyEvents
from botson.brain.reply_schema import reply_chars_max, reply_json, reply_schema, reply_tokens
from botson.brain.reply_state import HeldText, ReplyState
from botson.brain.sentiment_cues import open_sentiments
from botson.brain.stream import ReplyStream
from botson.brain.summary import Summariser
from botson.brain.tagged import REPLY_FORMATS, tagged_grammar, tagged_messages
from botson.events import Event, FirstToken, StageError
from botson.profile import Profile

__all__ = ["APOLOGY_TEXT", "Brain", "PendingReply", "reply_schema", "reply_tokens"]

REPLY_TIMEOUT_S = 30.0
"""Default longest wait for one backend's whole reply, seconds."""
SMALL_MODEL_AUTO_FORMAT = "json"
"""brain.reply_format = "auto" for a small model (discover.is_small_model: the in-process one, or under 2B by name on
a server): JSON under its schema, by measurement (`botson eval brain --model embedded`: SmolLM2 tagged said
"serious" to 6 of 6 happy utterances; sentiment agreement 90.6 -> 78.1 %; docs/latency.md)."""


class Brain:
    """Holds the conversation and asks the backends, in order, for each reply."""

    def __init__(self, profile: Profile, backends: list[ChatBackend], reply_timeout_s: float = REPLY_TIMEOUT_S,
                 memory: str = "conversation", memory_answers: str = "auto", reply_format: str = "auto",
                 cut_replies: str = "auto") -> None:
        if reply_format not in REPLY_FORMATS:
            raise ValueError(f"brain.reply_format = {reply_format!r}: allowed values are {', '.join(REPLY_FORMATS)}")
        if cut_replies not in CUT_REPLIES:
            raise ValueError(f"brain.cut_replies = {cut_replies!r}: allowed values are {', '.join(CUT_REPLIES)}")
        self.profile = profile
        self.backends = backends
        self.reply_timeout_s = reply_timeout_s
        self.history = History()
        self.prompt = prompt_messages(profile.preprompt)
        self._held: HeldText | None = None
        self.sight: Callable[[], tuple[bytes | None, str]] | None = None
        """The eyes' (JPEG at the end of the turn, one line about it), when there is a camera."""
        self.vision = False
        """brain.vision: remote models get the image; the embedded model gets the line."""
        self._said = RecentSentences()
        """The sentences the robot said in its recent replies (not said again, repeats.py)."""
        self._asked: set[str] = set()
        """What the person said (as sentence keys) earlier in this conversation."""
        self.memory_mode = memory if profile.memory else "off"
        """'conversation', 'participant' or 'off' (always off for a profile with memory = false)."""
        self.memory = Memory()
        self.memory_answers = memory_answers
        """Who answers an ask-back: 'rules', 'model', or 'auto' (the rules for a small model; brain.memory_answers)."""
        self.schema = reply_schema(profile, remember=self.memory_mode != "off")
        self.reply_format = reply_format
        """brain.reply_format: 'auto', 'json' or 'tagged' (see reply_format_for)."""
        self.cut_replies = cut_replies
        """brain.cut_replies: 'auto', 'marked' or 'dropped' (see cut_replies_for)."""
        self.tagged_fits = set(self.schema["properties"]) == {"Sentiment", "Response"} and \
            bool(split_preprompt(profile.preprompt)[1])
        """The tagged form can carry this profile's replies: no Gesture or memory field, and example turns to
        show it (the paper's profile has none: it keeps the paper's JSON)."""
        self.events = ReplyEvents(profile, self.schema)
        """Makes the reply's events from what the model streams."""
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
        self._said.clear()
        self._asked = set()
        participant = self.memory_mode == "participant"
        self.memory = Memory(facts or ()) if participant else Memory()
        self._keeper = keep if participant else None

    def reply_format_for(self, backend: ChatBackend) -> str:
        """'tagged' or 'json' for this backend's replies: brain.reply_format where the profile fits the tagged
        form (else JSON), and with 'auto' tagged for a capable model, SMALL_MODEL_AUTO_FORMAT for a small one."""
        if self.reply_format == "json" or not self.tagged_fits:
            return "json"
        if self.reply_format == "tagged" or not is_small_model(backend.name):
            return "tagged"
        return SMALL_MODEL_AUTO_FORMAT

    def cut_replies_for(self, backend: ChatBackend) -> str:
        """'marked' or 'dropped': how this backend is shown a reply the person cut. brain.cut_replies, and with
        'auto' dropped for a small model (SmolLM2 said the heard fragment again as its next reply, marked or not:
        docs/brain.md, "A reply the person cut"), marked for a capable one."""
        if self.cut_replies != "auto":
            return self.cut_replies
        return "dropped" if is_small_model(backend.name) else "marked"

    def messages_for(self, text: str, context_tokens: int = 2048, facts: bool = False,
                     reply_format: str = "json", cut_replies: str = "marked") -> list[Message]:
        """Pre-prompt, as much of the dialogue as fits the context window, the memory note, the new utterance.

        The note goes with the profile's memory_note, or with `facts` (a model that answers ask-backs itself).
        The history is kept as JSON; with reply_format 'tagged' the replies are sent in the tagged form.
        A reply the person cut is shown as cut_replies says (cut_replies_for)."""
        user: Message = {"role": "user", "content": text}
        noted = self.memory_mode != "off" and (self.profile.memory_note or facts)
        note = self.memory.note() if noted else ""
        if self.history.summary:
            note = f"{note} Earlier in this conversation: {self.history.summary}".strip()
        room = context_tokens - (approx_tokens({"content": note}) if note else 0)
        fitted = self.history.fit(self.prompt, user, room, reply_tokens(self.profile), cut_replies)
        messages = with_note(fitted, note)
        return tagged_messages(messages, self.profile.sentiment_names) if reply_format == "tagged" else messages

    async def respond(self, text: str, turn: int = 0) -> AsyncIterator[Event]:
        """Events of one reply: FirstToken, SentimentKnown, ReplySentence..., ReplyDone. Never raises.

        The history and the held text change when the stream has ended."""
        reply = ReplyState(self.new_budget(), turn=turn)
        async for event in self._respond(text, turn, reply):
            yield event
        self._apply(reply)

    def new_budget(self) -> WordBudget:
        """The word budget of one reply: the profile's limit, and the conversation's sentences not to repeat."""
        return WordBudget(self.profile.word_budget, self.profile.word_budget_slack, self._said.keys())

    def speculate(self, text: str, turn: int = 0) -> PendingReply:
        """A reply that changes nothing in the brain until its commit() (a speculative reply)."""
        return PendingReply(self, text, turn)

    def _apply(self, reply: ReplyState) -> None:
        """Make a used reply's changes: the exchange into the history, its held text for the next turn."""
        self._held = reply.held_next
        self._said.add_reply([" ".join(reply.budget.spoken), reply.offer])  # pieces joined: a clause with its sentence
        self._asked.add(sentence_key(reply.heard))
        if self.memory_mode != "off" and reply.heard:  # even when every backend failed: the person still said it
            self.memory.hear(reply.heard)
            self.memory.note_from_model(reply.noted)
            if self._keeper:
                self._keeper(self.memory.items())
        if reply.exchange:
            self.history.add(*reply.exchange, turn=reply.turn)
            self.prefill_next()
            if self.backends:
                self.summariser.maybe_start(self.backends[0], self.history, self.prompt, reply_tokens(self.profile))

    def note_interrupted(self, turn: int, text: str, spoken: str, sentiment: str) -> None:
        """The person cut this turn's reply: the history keeps only what they heard of it, and a model is shown
        it marked as cut there, or not at all (cut_replies_for).

        Nothing heard: the exchange is left out; the turn loop answers these words with the next ones, or (a new
        turn) keeps them unanswered with note_unanswered."""
        if not spoken:
            self._held = None
            self.history.drop_turn(turn)
            return
        self._keep_cut(turn, text, spoken, sentiment)

    def note_unanswered(self, turn: int, text: str, sentiment: str) -> None:
        """The person heard no word of this turn's reply and went on to something new (a new turn, not their words
        going on): the history keeps their words with an empty reply, and a model is shown it as a cut reply,
        marked unanswered (history.UNANSWERED_NOTE) or not at all (cut_replies_for: a small model copies the
        last assistant turn, note included)."""
        if text:
            self._keep_cut(turn, text, "", sentiment)
        else:
            self._held = None

    def _keep_cut(self, turn: int, text: str, spoken: str, sentiment: str) -> None:
        """The exchange as the person heard it, and as a model is shown it (cut_marked)."""
        self._held = None
        self.history.amend_or_add(turn, text, reply_json(sentiment, spoken),
                                  marked_text=reply_json(sentiment, cut_marked(spoken)))
        self.prefill_next()

    def prefill_next(self) -> None:
        """Give the conversation so far to a first backend that keeps a KV cache (the embedded model), while
        the robot speaks: the next turn's request then evaluates only the person's new words."""
        backend = self.backends[0] if self.backends else None
        prefill = getattr(backend, "prefill", None)
        if backend is None or prefill is None:
            return
        messages = self.messages_for("", backend.context_tokens, facts=not self.rules_answer(backend),
                                     reply_format=self.reply_format_for(backend),
                                     cut_replies=self.cut_replies_for(backend))
        prefill(messages[:-1])  # everything but the (empty) new words

    async def _respond(self, text: str, turn: int, reply: ReplyState) -> AsyncIterator[Event]:
        """The events of one reply; what it would change in the brain is written into reply only."""
        self.summariser.cancel()  # the model is needed now; the summary is tried again after this reply
        reply.heard = text
        reply.asked_again = sentence_key(text) in self._asked
        held = self._held
        if held and asks_for_more(text):
            for event in self.events.continued(text, held, reply, turn):
                yield event
            return
        answer = self.memory.answer(text) if self.memory_mode != "off" else ""
        for backend in self.backends:
            if answer and self.rules_answer(backend):
                break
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
            finished = self.events.finish(text, reader, reply, backend.name, turn)
            if not reply.started and reply.foreign:
                message = f"{backend.name}: {FOREIGN_NOTE}"
                reply.errors.append(message)
                yield StageError(turn=turn, stage="brain", message=message)
                continue
            for event in finished:
                yield event
            return
        ending = self.events.from_memory(text, answer, reply, turn) if answer else self.events.apology(reply, turn)
        for event in ending:  # a small model's ask-back, or every backend failed: memory still knows the answer
            yield event

    def rules_answer(self, backend: ChatBackend) -> bool:
        """True when memory's rules answer this backend's ask-backs (brain.memory_answers; 'auto': a small model)."""
        if self.memory_answers == "auto":
            return is_small_model(backend.name)
        return self.memory_answers == "rules"

    def schema_for(self, text: str) -> dict[str, Any]:
        """This turn's reply schema: with the profile's sentiment_cues, only the sentiments the words leave open."""
        if not self.profile.sentiment_cues:
            return self.schema
        sentiment = {**self.schema["properties"]["Sentiment"], "enum": open_sentiments(text, self.profile)}
        return {**self.schema, "properties": {**self.schema["properties"], "Sentiment": sentiment}}

    def open_stream(self, backend: ChatBackend, messages: list[Message], text: str,
                    max_tokens: int) -> AsyncIterator[str]:
        """The backend's stream held to this turn's reply format: the JSON schema, or for the tagged form no
        schema and, for a backend that takes one (llama.cpp), a grammar with the sentiments left open."""
        if self.reply_format_for(backend) == "json":
            return backend.stream(messages, self.schema_for(text), max_tokens)
        if getattr(backend, "accepts_grammar", False):
            names = self.schema_for(text)["properties"]["Sentiment"]["enum"]
            return cast(GrammarBackend, backend).stream(messages, None, max_tokens, grammar=tagged_grammar(names))
        return backend.stream(messages, None, max_tokens)

    async def _deltas(self, backend: ChatBackend, messages: list[Message], text: str) -> AsyncGenerator[str, None]:
        """The backend's deltas, cut off with a BackendError when the reply takes too long."""
        stream = self.open_stream(backend, messages, text, reply_tokens(self.profile))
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

    async def _stream_one(self, backend: ChatBackend, text: str, reader: ReplyStream, reply: ReplyState,
                          turn: int) -> AsyncIterator[Event]:
        """Stream one backend's reply as events."""
        messages = self.messages_for(text, backend.context_tokens, facts=not self.rules_answer(backend),
                                     reply_format=self.reply_format_for(backend),
                                     cut_replies=self.cut_replies_for(backend))
        messages = self._with_sight(messages, backend)
        async with contextlib.aclosing(self._deltas(backend, messages, text)) as deltas:
            async for delta in deltas:
                if not reply.first_token:
                    reply.first_token = True
                    reply.notes += [redact(line) for line in getattr(backend, "retried", ())]  # a 429 or 500 waited out
                    yield FirstToken(turn=turn)
                for item in reader.feed(delta):
                    for event in self.events.emit(item, reply, turn):
                        yield event
                if word_count(reply.budget.held_text) >= self.profile.word_budget:
                    reader.cut_short = True
                    return  # enough held for the next turn: stop the model rather than wait
                if len(reader.raw) > reply_chars_max(self.profile):
                    reply.notes.append(f"cut at {len(reader.raw)} characters (the model ignored max_tokens)")
                    reader.cut_short = True
                    return
        reader.cut_short = getattr(backend, "finish_reason", "") == "length"  # max_tokens cut the reply

    def _with_sight(self, messages: list[Message], backend: ChatBackend) -> list[Message]:
        """What the camera saw, added to this request only (never to the history)."""
        if self.sight is None:
            return messages
        from botson.eyes.vision import with_sight

        jpeg, line = self.sight()
        return with_sight(messages, jpeg, line, self.vision and not backend.name.startswith("embedded"))


def _describe(exc: BaseException) -> str:
    """One line for a failure: the BackendError's message, or the exception's type and text."""
    if isinstance(exc, BackendError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}".splitlines()[0]
