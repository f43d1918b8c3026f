"""The realtime API's vocabulary as Botson reads it: the events it knows, and what a server event means for a reply.

Kept apart from the session (brain/realtime.py), which owns the websocket and the
waits: this module has no I/O, so every event can be read in a test as it is.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from botson.audio import Audio
from botson.brain.base import BackendError
from botson.brain.redact import redact

RATE_HZ = 24000
PCM_FORMAT = {"type": "audio/pcm", "rate": RATE_HZ}
SENTIMENT_TOOL = "show_sentiment"
HARMLESS_ERRORS = ("response_cancel_not_active", "item_truncate_invalid_item_id", "input_audio_buffer_commit_empty")
"""Error codes that follow from a race (a cancel after the reply ended): logged, not a failed turn."""
TRANSCRIBE_MODEL = "gpt-4o-mini-transcribe"
HANDLED = frozenset({
    "session.created", "session.updated", "input_audio_buffer.committed", "input_audio_buffer.cleared",
    "conversation.item.created", "conversation.item.added", "conversation.item.done", "conversation.item.truncated",
    "conversation.item.input_audio_transcription.completed", "conversation.item.input_audio_transcription.delta",
    "response.created", "response.done", "response.output_item.added", "response.output_item.done",
    "response.content_part.added", "response.content_part.done", "response.output_audio.delta",
    "response.output_audio.done", "response.output_audio_transcript.delta", "response.output_audio_transcript.done",
    "response.function_call_arguments.delta", "response.function_call_arguments.done", "rate_limits.updated",
    "input_audio_buffer.speech_started", "input_audio_buffer.speech_stopped", "error",
})
"""Server event types this client reads or knowingly skips; any other is logged once and ignored."""


@dataclass
class Sentiment:
    """The reply's sentiment is known."""

    name: str


@dataclass
class ReplyAudio:
    """A piece of the reply's audio (24 kHz), of assistant item item_id."""

    audio: Audio
    item_id: str


@dataclass
class SaidWords:
    """More of the transcript of what the model is saying."""

    text: str


@dataclass
class ReplyFinished:
    """The response ended: its whole transcript and status ('completed', 'cancelled', ...)."""

    transcript: str
    status: str


RealtimePart = Sentiment | ReplyAudio | SaidWords | ReplyFinished


def sentiment_tool(names: list[str]) -> dict[str, Any]:
    """The function the model is told to call first, with one of the profile's sentiments."""
    return {"type": "function", "name": SENTIMENT_TOOL,
            "description": "Call this first, before you speak, with the sentiment of your reply.",
            "parameters": {"type": "object", "properties": {"sentiment": {"type": "string", "enum": names}},
                           "required": ["sentiment"]}}


def instructions_for(preprompt: str, names: list[str], way: str) -> str:
    """The profile's pre-prompt, told to give the sentiment the chosen way instead of the JSON."""
    listed = ", ".join(names)
    if way == "tool":
        how = f"Before you speak, always call {SENTIMENT_TOOL} with the sentiment of your reply ({listed})."
    else:
        how = f"Begin every reply with the one word of its sentiment ({listed}), then a full stop, then the reply."
    return f"{preprompt}\n\nYou are speaking aloud: answer in plain speech, never JSON. {how}"


@dataclass
class ReplyProgress:
    """What one response has produced so far."""

    transcript: str = ""
    sentiment: str = ""
    audio_item: str = ""
    got_audio: bool = False
    call_id: str = ""


@dataclass(frozen=True)
class ReplyTranslator:
    """Turns one server event into the reply's parts, for the model called name with these sentiments."""

    name: str
    sentiments: list[str]
    way: str
    """How the sentiment comes: 'tool' (a function call) or 'prefix' (the reply's first word)."""

    def parts(self, event: dict[str, Any], turn: ReplyProgress) -> list[RealtimePart]:
        """What one server event means for the reply."""
        kind = event["type"]
        if kind == "error":
            code = str((event.get("error") or {}).get("code") or "")
            if code in HARMLESS_ERRORS:
                return []
            raise BackendError(f"{self.name}: {code or 'error'}: "
                               f"{redact(str((event.get('error') or {}).get('message', '')))[:200]}")
        if kind == "response.function_call_arguments.done" and event.get("name") == SENTIMENT_TOOL:
            turn.call_id = str(event.get("call_id", ""))
            return self._sentiment(sentiment_argument(event.get("arguments", "")), turn)
        if kind == "response.output_audio.delta":
            turn.got_audio, turn.audio_item = True, str(event.get("item_id", ""))
            samples = np.frombuffer(base64.b64decode(event.get("delta", "")), "<i2").astype(np.int16)
            return [ReplyAudio(Audio(samples, RATE_HZ), turn.audio_item)]
        if kind == "response.output_audio_transcript.delta":
            turn.transcript += str(event.get("delta", ""))
            return [*self._prefix(turn), SaidWords(str(event.get("delta", "")))]
        return []

    def _sentiment(self, name: str, turn: ReplyProgress) -> list[RealtimePart]:
        """A Sentiment part the first time a known one is given."""
        if turn.sentiment or name not in self.sentiments:
            return []
        turn.sentiment = name
        return [Sentiment(name)]

    def _prefix(self, turn: ReplyProgress) -> list[RealtimePart]:
        """The prefix way: the first word of the transcript, once it is complete."""
        if self.way != "prefix" or turn.sentiment:
            return []
        head = turn.transcript.lstrip()
        word = head.split(maxsplit=1)[0].strip(".,:!;[]").lower() if head else ""
        return self._sentiment(word, turn) if word and (len(head) > len(word) + 1) else []


def response_status(event: dict[str, Any]) -> str:
    """A response.done's status."""
    return str((event.get("response") or {}).get("status") or "completed")


def sentiment_argument(arguments: str) -> str:
    """The sentiment in a function call's JSON arguments ('' when they are not JSON)."""
    try:
        return str(json.loads(arguments).get("sentiment", "")).strip().lower()
    except (ValueError, AttributeError):
        return ""
