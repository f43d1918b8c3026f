"""The brain: the paper's single inference (reply + sentiment) with the whole dialogue as history."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Any

from botson.brain.base import BackendError, ChatBackend, Message
from botson.brain.parse import ParsedReply, parse_reply
from botson.brain.sentences import split_sentences
from botson.brain.stream import ReplyStream, StreamedSentiment
from botson.events import Event, FirstToken, ReplyDone, ReplySentence, SentimentKnown, StageError
from botson.profile import Profile

APOLOGY_TEXT = "Sorry, my brain is not answering right now. Please try again in a moment."
MAX_REPLY_TOKENS = 160


def reply_schema(profile: Profile) -> dict[str, Any]:
    """JSON schema with the paper's field names, Sentiment first so the gesture can start early."""
    return {
        "type": "object",
        "properties": {
            "Sentiment": {"type": "string", "enum": profile.sentiment_names},
            "Response": {"type": "string"},
        },
        "required": ["Sentiment", "Response"],
        "additionalProperties": False,
    }


class Brain:
    """Holds the conversation and asks the backends, in order, for each reply."""

    def __init__(self, profile: Profile, backends: list[ChatBackend]) -> None:
        self.profile = profile
        self.backends = backends
        self.history: list[Message] = []

    def new_conversation(self) -> None:
        """Start again from the pre-prompt (a button press)."""
        self.history = []

    def messages_for(self, text: str) -> list[Message]:
        """Pre-prompt, the dialogue so far, then the new utterance."""
        system: Message = {"role": "system", "content": self.profile.preprompt}
        return [system, *self.history, {"role": "user", "content": text}]

    async def respond(self, text: str, turn: int = 0) -> AsyncIterator[Event]:
        """Events of one reply: FirstToken, SentimentKnown, ReplySentence..., ReplyDone. Never raises."""
        messages = self.messages_for(text)
        for backend in self.backends:
            reader = ReplyStream(self.profile)
            events: list[Event] = []
            try:
                async for event in self._stream_one(backend, messages, reader, turn):
                    events.append(event)
                    yield event
            except BackendError as exc:
                yield StageError(turn=turn, stage="brain", message=f"{backend.name}: {exc}")
                if events:  # part of a reply already went out: finish it rather than start over
                    break
                continue
            parsed = parse_reply(reader.raw, self.profile)
            for event in self._finish(parsed, reader, events, backend.name, turn):
                yield event
            self._remember(text, parsed)
            return
        for event in self._apology(turn):
            yield event

    async def _stream_one(self, backend: ChatBackend, messages: list[Message], reader: ReplyStream,
                          turn: int) -> AsyncIterator[Event]:
        """Stream one backend's reply as events."""
        first = True
        async for delta in backend.stream(messages, reply_schema(self.profile), MAX_REPLY_TOKENS):
            if first:
                first = False
                yield FirstToken(turn=turn)
            for item in reader.feed(delta):
                if isinstance(item, StreamedSentiment):
                    yield SentimentKnown(turn=turn, sentiment=item.name)
                else:
                    yield ReplySentence(turn=turn, text=item.text)

    def _finish(self, parsed: ParsedReply, reader: ReplyStream, sent: list[Event], model: str,
                turn: int) -> list[Event]:
        """Whatever the stream did not already say, then ReplyDone."""
        out: list[Event] = []
        if not any(isinstance(e, SentimentKnown) for e in sent):
            out.append(SentimentKnown(turn=turn, sentiment=parsed.sentiment))
        if not any(isinstance(e, ReplySentence) for e in sent):
            out.extend(ReplySentence(turn=turn, text=s) for s in split_sentences(parsed.response))
        sentiment = next((e.sentiment for e in sent if isinstance(e, SentimentKnown)), parsed.sentiment)
        out.append(ReplyDone(turn=turn, text=parsed.response, sentiment=sentiment,
                             repaired=parsed.repaired, raw=reader.raw, model=model))
        return out

    def _apology(self, turn: int) -> list[Event]:
        """Last resort when every backend failed: a spoken apology with the serious gesture."""
        sentiment = self.profile.fallback_sentiment
        return [SentimentKnown(turn=turn, sentiment=sentiment), ReplySentence(turn=turn, text=APOLOGY_TEXT),
                ReplyDone(turn=turn, text=APOLOGY_TEXT, sentiment=sentiment, repaired=["all backends failed"])]

    def _remember(self, text: str, parsed: ParsedReply) -> None:
        """Append the exchange to the history in the paper's JSON form."""
        reply = '{"Sentiment": "%s", "Response": %s}' % (parsed.sentiment, _json_str(parsed.response))
        self.history += [{"role": "user", "content": text}, {"role": "assistant", "content": reply}]


def _json_str(text: str) -> str:
    """A JSON string literal."""
    import json

    return json.dumps(text)
