"""A realtime speech-to-speech model (OpenAI's gpt-realtime, or an Azure deployment) through the openai SDK.

The person's audio goes up while they speak (input_audio_buffer.append); by
default Botson's own ears end the turn (server turn detection off, then
commit and response.create), or the server's server_vad / semantic_vad when
configured. The reply's audio comes back as it is made. The sentiment travels
as a function call the model is told to make first (measured best: see
docs/realtime.md), or, with sentiment = 'prefix', as the first word of the
spoken reply. The session keeps the conversation; a new connection is given
the earlier exchanges as text. Every wait has a timeout; a malformed or
unknown event is ignored and logged once; keys are never formatted.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
import logging
import os
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from botson.audio import Audio
from botson.brain.base import BackendError
from botson.brain.realtime_protocol import (
    HANDLED,
    PCM_FORMAT,
    RATE_HZ,
    TRANSCRIBE_MODEL,
    RealtimePart,
    ReplyFinished,
    ReplyProgress,
    ReplyTranslator,
    response_status,
    sentiment_tool,
)
from botson.brain.redact import redact, register_secret
from botson.events import now_ms

log = logging.getLogger("botson.realtime")
TURN_DETECTIONS = ("botson", "server_vad", "semantic_vad")
SENTIMENT_WAYS = ("tool", "prefix")


@dataclass(frozen=True)
class RealtimeSettings:
    """How to reach one realtime model, and how it should take turns and give the sentiment."""

    model: str
    """Model (OpenAI) or deployment (Azure) name."""
    key_env: str
    base_url: str = ""
    azure_endpoint: str = ""
    azure_api_version: str = ""
    websocket_base_url: str = ""
    """Overrides the websocket URL (a loopback server standing in for Azure in tests)."""
    voice: str = "marin"
    turn_detection: str = "botson"
    sentiment: str = "tool"
    connect_timeout_s: float = 5.0
    first_audio_timeout_s: float = 5.0
    """Longest wait from response.create to the first audio (a server that never sends audio)."""
    stall_timeout_s: float = 5.0

    @property
    def name(self) -> str:
        """Shown in events and the record."""
        return f"{'azure-realtime' if self.azure_endpoint else 'realtime'}:{self.model}"


@dataclass
class _Closed:
    """The reader's sentinel: the websocket closed."""

    reason: str


@dataclass
class RealtimeSession:
    """One websocket session with a realtime model; reconnects with the conversation replayed as text."""

    settings: RealtimeSettings
    instructions: str
    sentiments: list[str]
    client_factory: Any = None
    exchanges: list[tuple[str, str]] = field(default_factory=list)
    """(what the person said, what the robot said) so far, replayed into a new session."""

    def __post_init__(self) -> None:
        self._key = os.environ.get(self.settings.key_env, "")
        register_secret(self._key)
        self._conn: Any = None
        self._events: asyncio.Queue[dict[str, Any] | _Closed] = asyncio.Queue()
        self._reader: asyncio.Task[None] | None = None
        self._logged: set[str] = set()
        self.heard: dict[str, str] = {}
        """Input transcripts by user item id."""
        self.heard_at_ms: dict[str, float] = {}
        """When each input transcript arrived (events.now_ms)."""
        self.last_user_item = ""
        self._heard_now = asyncio.Event()

    @property
    def name(self) -> str:
        """realtime:MODEL or azure-realtime:DEPLOYMENT."""
        return self.settings.name

    @property
    def connected(self) -> bool:
        """True while the websocket is open."""
        return self._conn is not None and self._reader is not None and not self._reader.done()

    def _client(self) -> Any:
        """AsyncOpenAI or AsyncAzureOpenAI for the settings."""
        import openai

        s = self.settings
        if s.azure_endpoint:
            return openai.AsyncAzureOpenAI(azure_endpoint=s.azure_endpoint, api_version=s.azure_api_version,
                                           api_key=self._key, websocket_base_url=s.websocket_base_url or None)
        return openai.AsyncOpenAI(api_key=self._key, base_url=s.base_url or None,
                                  websocket_base_url=s.websocket_base_url or None)

    async def open(self) -> None:
        """Connect, configure the session, check the agreed audio format, replay the conversation."""
        if self.connected:
            return
        if not self._key:
            raise BackendError(f"the API key for {self.name} is missing: set {self.settings.key_env}")
        client = (self.client_factory or self._client)()
        try:
            manager = client.realtime.connect(model=self.settings.model)
            self._conn = await asyncio.wait_for(manager.enter(), self.settings.connect_timeout_s)
        except Exception as exc:  # noqa: BLE001 - classified into one line
            self._conn = None
            raise self._connect_error(exc) from None
        self._events = asyncio.Queue()
        self._reader = asyncio.create_task(self._read())
        await self._conn.session.update(session=self._session_config())
        updated = await self._next("session.updated", self.settings.connect_timeout_s)
        self._check_format(updated.get("session", {}))
        for said, answered in self.exchanges:
            await self._replay(said, answered)

    def _connect_error(self, exc: Exception) -> BackendError:
        """One line for a failed connection: refused key, wrong model, unreachable."""
        status = getattr(getattr(exc, "response", None), "status_code", None) or getattr(exc, "status_code", None)
        where = self.settings.azure_endpoint or self.settings.base_url or "api.openai.com"
        if status == 401:
            return BackendError(f"401 unauthorized: {redact(where)} refused the key in {self.settings.key_env}")
        if status in (403, 404):
            return BackendError(f"{status}: {redact(where)} has no realtime model '{self.settings.model}' for this key")
        if isinstance(exc, TimeoutError):
            return BackendError(f"no answer from {redact(where)} within {self.settings.connect_timeout_s:g} s",
                                transient=True)
        return BackendError(f"cannot connect to the realtime model at {redact(where)} "
                            f"({type(exc).__name__}: {redact(str(exc))[:120]})", transient=True)

    def _session_config(self) -> dict[str, Any]:
        """session.update: audio formats, voice, turn detection, transcription, instructions, the sentiment tool."""
        s = self.settings
        detection = None if s.turn_detection == "botson" else {"type": s.turn_detection, "create_response": True,
                                                                "interrupt_response": True}
        config: dict[str, Any] = {
            "type": "realtime", "instructions": self.instructions, "output_modalities": ["audio"],
            "audio": {"input": {"format": PCM_FORMAT, "turn_detection": detection,
                                "transcription": {"model": TRANSCRIBE_MODEL}},
                      "output": {"format": PCM_FORMAT, "voice": s.voice}}}
        if s.sentiment == "tool":
            config["tools"] = [sentiment_tool(self.sentiments)]
            config["tool_choice"] = "auto"
        return config

    def _check_format(self, session: dict[str, Any]) -> None:
        """The server must agree to 24 kHz PCM both ways: anything else is a one-line error naming it."""
        audio = session.get("audio") or {}
        for side in ("input", "output"):
            agreed = (audio.get(side) or {}).get("format") or PCM_FORMAT
            if agreed.get("type") != "audio/pcm" or agreed.get("rate", RATE_HZ) != RATE_HZ:
                raise BackendError(f"{self.name}: the server agreed to {side} audio {json.dumps(agreed)}; "
                                   f"Botson speaks only audio/pcm at {RATE_HZ} Hz")

    async def _replay(self, said: str, answered: str) -> None:
        """One earlier exchange into a new session's conversation, as text."""
        for role, kind, text in (("user", "input_text", said), ("assistant", "output_text", answered)):
            if text:
                await self._conn.conversation.item.create(
                    item={"type": "message", "role": role, "content": [{"type": kind, "text": text}]})

    async def _read(self) -> None:
        """Every server event into the queue; malformed and unknown ones logged once and dropped."""
        try:
            while True:
                raw = await self._conn.recv_bytes()
                try:
                    event = json.loads(raw)
                    kind = str(event["type"])
                except (ValueError, KeyError, TypeError):
                    self._log_once("malformed", "ignored a malformed event from the realtime server")
                    continue
                if kind not in HANDLED:
                    self._log_once(kind, f"ignored an unknown realtime event type {kind!r}")
                    continue
                self._note(event)
                self._events.put_nowait(event)
        except Exception as exc:  # noqa: BLE001 - a closed socket ends the reader
            self._events.put_nowait(_Closed(type(exc).__name__))

    def _note(self, event: dict[str, Any]) -> None:
        """Keep the person's transcripts and the last user item as they come."""
        kind = event["type"]
        if kind == "input_audio_buffer.committed":
            self.last_user_item = str(event.get("item_id", ""))
        elif kind == "conversation.item.input_audio_transcription.completed":
            self.heard[str(event.get("item_id", ""))] = str(event.get("transcript", "")).strip()
            self.heard_at_ms[str(event.get("item_id", ""))] = now_ms()
            self._heard_now.set()

    def _log_once(self, key: str, message: str) -> None:
        """A warning the first time only."""
        if key not in self._logged:
            self._logged.add(key)
            log.warning("%s", message)

    async def _next(self, kind: str, timeout_s: float) -> dict[str, Any]:
        """Wait for one event type (others before it are dropped)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while True:
            event = await self._get(deadline - loop.time(), f"waiting for {kind}")
            if event["type"] == kind:
                return event
            if event["type"] == "error":
                raise BackendError(f"{self.name}: {redact(str(event.get('error', {}).get('message', '')))[:200]}")

    async def _get(self, timeout_s: float, doing: str) -> dict[str, Any]:
        """The next event, or a BackendError when the socket closed or nothing came in time."""
        try:  # asyncio.timeout, not wait_for: 3.11's wait_for swallows a cancel that lands as an event arrives
            async with asyncio.timeout(max(timeout_s, 0.001)):
                event = await self._events.get()
        except TimeoutError:
            raise BackendError(f"{self.name}: nothing from the server for {timeout_s:.1f} s ({doing})",
                               transient=True) from None
        if isinstance(event, _Closed):
            self._conn = None
            raise BackendError(f"{self.name}: the websocket closed ({doing})", transient=True)
        return event

    async def heard_words(self, timeout_s: float) -> str:
        """The server's transcript of the last committed turn, waiting up to timeout_s ('' if none came)."""
        item = self.last_user_item
        with contextlib.suppress(TimeoutError):
            while item and item not in self.heard:
                self._heard_now.clear()
                await asyncio.wait_for(self._heard_now.wait(), timeout_s)
        return self.heard.get(item, "")

    async def append(self, samples: np.ndarray, rate_hz: int) -> None:
        """Send a frame of the person's audio up (resampled to 24 kHz); a closed session ignores it."""
        if not self.connected:
            return
        pcm = Audio(samples, rate_hz).resampled(RATE_HZ).samples.astype("<i2").tobytes()
        with contextlib.suppress(Exception):
            await self._conn.input_audio_buffer.append(audio=base64.b64encode(pcm).decode())

    async def clear_input(self) -> None:
        """Forget the audio sent since the last commit (nobody spoke)."""
        if self.connected:
            with contextlib.suppress(Exception):
                await self._conn.input_audio_buffer.clear()

    async def respond(self) -> AsyncIterator[RealtimePart]:
        """One reply: commit and response.create (Botson's turn-taking), then its parts as they come."""
        if not self.connected:
            raise BackendError(f"{self.name}: not connected", transient=True)
        if self.settings.turn_detection == "botson":
            self._drain()  # with server turn detection the reply may already be under way: keep its events
            await self._conn.input_audio_buffer.commit()
            await self._conn.response.create()
        turn = ReplyProgress()
        translate = ReplyTranslator(self.name, self.sentiments, self.settings.sentiment)
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.settings.first_audio_timeout_s
        while True:
            wait_s = deadline - loop.time() if not turn.got_audio else self.settings.stall_timeout_s
            event = await self._get(wait_s, "waiting for the reply's audio" if not turn.got_audio else "mid-reply")
            for part in translate.parts(event, turn):
                yield part
            if event["type"] == "response.done":
                if not turn.got_audio and turn.call_id and response_status(event) == "completed":
                    await self._answer_call(turn.call_id)  # the model called the function alone: now it speaks
                    turn.call_id = ""
                    continue
                yield ReplyFinished(turn.transcript.strip(), response_status(event))
                return

    def _drain(self) -> None:
        """Drop events left from an earlier reply (late deltas after a cancel)."""
        while not self._events.empty():
            event = self._events.get_nowait()
            if isinstance(event, _Closed):
                self._events.put_nowait(event)
                return

    async def _answer_call(self, call_id: str) -> None:
        """Tell the model its sentiment was shown, and ask it to speak."""
        await self._conn.conversation.item.create(
            item={"type": "function_call_output", "call_id": call_id, "output": json.dumps({"shown": True})})
        await self._conn.response.create()

    async def cancel(self, item_id: str, played_ms: float) -> None:
        """Barge-in: stop the response and cut the assistant item at what the person heard."""
        if not self.connected:
            return
        with contextlib.suppress(Exception):
            await self._conn.response.cancel()
            if item_id:
                await self._conn.conversation.item.truncate(item_id=item_id, content_index=0,
                                                            audio_end_ms=int(played_ms))

    def remember(self, said: str, answered: str) -> None:
        """Keep one exchange for a future reconnection."""
        self.exchanges.append((said, answered))

    def forget(self) -> None:
        """A new conversation: the next connection starts from the instructions."""
        self.exchanges.clear()

    async def close(self) -> None:
        """Close the websocket."""
        conn, self._conn = self._conn, None
        if self._reader:
            self._reader.cancel()
        if conn is not None:
            with contextlib.suppress(Exception):
                await asyncio.wait_for(conn.close(), 2.0)


