"""One connection to the reference realtime server: its session settings, input buffer, conversation and replies."""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
from typing import Any

import numpy as np

from botson.audio import Audio
from botson.bench.realtime_server import (
    CHUNK_MS,
    EAGER_SILENCE_MS,
    RATE_HZ,
    RealtimeReferenceServer,
    _id,
    now_s,
    pcm_b64,
)

PCM = {"type": "audio/pcm", "rate": RATE_HZ}
QUIET_LEVEL = 300
"""Peak (int16) under which an input chunk counts as quiet, for the eager transcription."""


class ReferenceSession:
    """The server side of one session: dispatches client events, plays the model."""

    def __init__(self, server: RealtimeReferenceServer, ws: Any) -> None:
        self.server, self.ws = server, ws
        self.config: dict[str, Any] = {"type": "realtime", "model": "gpt-realtime", "output_modalities": ["audio"],
                                       "audio": {"input": {"format": PCM, "turn_detection": None},
                                                 "output": {"format": PCM, "voice": "marin"}}}
        self.buffer = bytearray()
        self.quiet_ms = 0.0
        self.eager: tuple[int, asyncio.Future[str]] | None = None
        """(buffer length transcribed, its transcript) when the server transcribed during a pause."""
        self.words: asyncio.Future[str] | None = None
        """What the model answers to in the last committed turn."""
        self.announcing: asyncio.Task[None] | None = None
        self.speaking = False
        """Server turn detection: the person is speaking."""
        self.speech_item = ""
        self.reply: asyncio.Task[None] | None = None
        self.owes_speech = False
        """tool_alone: the sentiment call was answered on its own; the next response speaks."""

    async def send(self, event: dict[str, Any]) -> None:
        """One server event."""
        await self.server.send(self.ws, event)

    async def run(self) -> None:
        """session.created, then every client event until the socket closes."""
        await self.send({"type": "session.created", "session": self.config})
        async for message in self.ws:
            try:
                event = json.loads(message)
            except json.JSONDecodeError:
                await self._error("invalid_json", "the message is not JSON")
                continue
            self.server.received.append(event)
            handler = getattr(self, "on_" + str(event.get("type", "")).replace(".", "_"), None)
            if handler is None:
                await self._error("unknown_event", f"unknown event type {event.get('type')!r}")
                continue
            await handler(event)
        if self.reply:
            self.reply.cancel()

    async def _error(self, code: str, message: str) -> None:
        """An error event, as the API sends for a bad client event."""
        await self.send({"type": "error", "error": {"type": "invalid_request_error", "code": code,
                                                     "message": message}})

    async def on_session_update(self, event: dict[str, Any]) -> None:
        """Merge the session settings (fault 'pcmu': agree to another output format)."""
        update = dict(event.get("session", {}))
        audio = update.pop("audio", {})
        self.config.update(update)
        for side in ("input", "output"):
            self.config["audio"][side].update(audio.get(side, {}))
        if self.server.fault == "pcmu":
            self.config["audio"]["output"]["format"] = {"type": "audio/pcmu"}
        await self.send({"type": "session.updated", "session": self.config})

    async def on_input_audio_buffer_append(self, event: dict[str, Any]) -> None:
        """Add audio; when a quiet stretch begins, transcribe what there is so the words are ready at the commit."""
        chunk = base64.b64decode(event.get("audio", ""))
        self.buffer += chunk
        samples = np.frombuffer(chunk[: len(chunk) // 2 * 2], "<i2")
        loud = bool(len(samples)) and int(np.abs(samples.astype(np.int32)).max()) > QUIET_LEVEL
        was_quiet_ms = self.quiet_ms
        self.quiet_ms = 0.0 if loud else self.quiet_ms + 1000 * len(samples) / RATE_HZ
        if loud:
            self.eager = None
        elif was_quiet_ms < EAGER_SILENCE_MS <= self.quiet_ms:
            self.eager = (len(self.buffer), self._transcribe(bytes(self.buffer)))
        await self._detect_turn(bool(loud), was_quiet_ms)

    async def _detect_turn(self, loud: bool, was_quiet_ms: float) -> None:
        """Server turn detection (server_vad / semantic_vad, both by silence here): speech started, stopped,
        then the server commits and replies itself."""
        detection = self.config["audio"]["input"].get("turn_detection") or {}
        if not detection:
            return
        at_ms = int(len(self.buffer) / 2 / RATE_HZ * 1000)
        if loud and not self.speaking:
            self.speaking, self.speech_item = True, _id("item")
            await self.send({"type": "input_audio_buffer.speech_started", "audio_start_ms": at_ms,
                             "item_id": self.speech_item})
        silence_ms = int(detection.get("silence_duration_ms") or 500)
        if self.speaking and was_quiet_ms < silence_ms <= self.quiet_ms:
            self.speaking = False
            await self.send({"type": "input_audio_buffer.speech_stopped", "audio_end_ms": at_ms,
                             "item_id": self.speech_item})
            await self.on_input_audio_buffer_commit({})
            if detection.get("create_response", True):
                await self.on_response_create({})

    def _transcribe(self, pcm: bytes) -> asyncio.Future[str]:
        """Whisper on the audio, in a worker thread."""
        return asyncio.ensure_future(asyncio.to_thread(self.server.transcribe, pcm))

    async def on_input_audio_buffer_clear(self, _event: dict[str, Any]) -> None:
        """Forget the buffer."""
        self.buffer, self.eager = bytearray(), None
        await self.send({"type": "input_audio_buffer.cleared"})

    async def on_input_audio_buffer_commit(self, _event: dict[str, Any]) -> None:
        """The buffer becomes a user item; its transcript follows (input transcription)."""
        pcm, eager = bytes(self.buffer), self.eager
        self.buffer, self.eager, self.quiet_ms = bytearray(), None, 0.0
        item_id = _id("item")
        await self.send({"type": "input_audio_buffer.committed", "item_id": item_id, "previous_item_id": None})
        await self.send({"type": "conversation.item.created", "previous_item_id": None, "item": {
            "id": item_id, "type": "message", "role": "user", "status": "completed",
            "content": [{"type": "input_audio", "transcript": None}]}})
        heard = eager[1] if eager else self._transcribe(pcm)
        entry = {"id": item_id, "role": "user", "text": ""}
        self.server.conversation.append(entry)
        self.words = asyncio.ensure_future(self._words_for_reply(heard))
        self.announcing = asyncio.create_task(self._announce(item_id, entry, heard, len(pcm)))

    async def _words_for_reply(self, heard: asyncio.Future[str]) -> str:
        """What the model answers: the next scripted line (the bench), else the person's transcribed words."""
        script = self.server.script
        if script:
            self.server.scripted_turns += 1
            return script[(self.server.scripted_turns - 1) % len(script)]
        return await heard

    async def _announce(self, item_id: str, entry: dict[str, Any], heard: asyncio.Future[str], size: int) -> None:
        """The input transcription event, whenever Whisper is done (as the API sends it, apart from the reply)."""
        entry["text"] = await heard
        with contextlib.suppress(Exception):  # the client may have gone before Whisper was done
            await self.send({"type": "conversation.item.input_audio_transcription.completed", "item_id": item_id,
                             "content_index": 0, "transcript": entry["text"],
                             "usage": {"type": "duration", "seconds": round(size / 2 / RATE_HZ, 2)}})

    async def on_conversation_item_create(self, event: dict[str, Any]) -> None:
        """A text item (a history replay, or a function call's output)."""
        item = {"id": _id("item"), **event.get("item", {})}
        if item.get("type") == "message":
            text = " ".join(str(c.get("text", "")) for c in item.get("content", []))
            self.server.conversation.append({"id": item["id"], "role": item.get("role"), "text": text})
        await self.send({"type": "conversation.item.created", "previous_item_id": None, "item": item})

    async def on_conversation_item_truncate(self, event: dict[str, Any]) -> None:
        """Cut an assistant item's audio (and its text, by the same share) at what the person heard."""
        played_ms = int(event.get("audio_end_ms", 0))
        for item in self.server.conversation:
            if item["id"] == event.get("item_id") and item.get("audio_ms"):
                words = item["text"].split()
                item["text"] = " ".join(words[: round(len(words) * min(1.0, played_ms / item["audio_ms"]))])
        await self.send({"type": "conversation.item.truncated", "item_id": event.get("item_id", ""),
                         "content_index": int(event.get("content_index", 0)), "audio_end_ms": played_ms})

    async def on_response_create(self, _event: dict[str, Any]) -> None:
        """Start a reply in the background (one at a time)."""
        if self.reply and not self.reply.done():
            await self._error("conversation_already_has_active_response", "a response is in progress")
            return
        self.reply = asyncio.create_task(ReferenceReply(self, now_s()).run())

    async def on_response_cancel(self, _event: dict[str, Any]) -> None:
        """Stop the current reply; it ends with status 'cancelled'."""
        if self.reply and not self.reply.done():
            self.reply.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self.reply


class ReferenceReply:
    """One response: the sentiment first as the session asked, then the spoken reply in timed deltas."""

    def __init__(self, session: ReferenceSession, start_s: float) -> None:
        self.session, self.server, self.start_s = session, session.server, start_s
        self.id = _id("resp")
        self.output: list[dict[str, Any]] = []

    def _tool(self) -> str:
        """The name of the session's sentiment function, or '' when it declared none."""
        for tool in self.session.config.get("tools") or []:
            if tool.get("type") == "function":
                return str(tool.get("name", ""))
        return ""

    async def run(self) -> None:
        """The whole response; a cancel ends it with status 'cancelled'."""
        send, tool = self.session.send, self._tool()
        await send({"type": "response.created", "response": self._response("in_progress")})
        if self.server.fault == "unknown":
            await send({"type": "response.thinking.delta", "response_id": self.id})
            await self.server.ws_send_raw(self.session.ws, "{not json")
        if self.server.fault == "no_audio":
            return
        words = await self.session.words if self.session.words else ""
        sentiment, text, audio = self.server.reply_for(words, not tool)
        try:
            if tool and not self.session.owes_speech:
                await self._call(tool, sentiment)
                if self.server.style == "tool_alone":
                    self.session.owes_speech = True
                    await send({"type": "response.done", "response": self._response("completed")})
                    return
            self.session.owes_speech = False
            await self._speak(text, audio)
        except asyncio.CancelledError:
            await send({"type": "response.done", "response": self._response("cancelled")})
            raise
        await send({"type": "response.done", "response": self._response("completed")})

    def _response(self, status: str) -> dict[str, Any]:
        """The response object as the API shows it."""
        return {"id": self.id, "object": "realtime.response", "status": status, "output": self.output,
                "output_modalities": ["audio"], "conversation_id": "conv_reference"}

    async def _call(self, name: str, sentiment: str) -> None:
        """The sentiment function call: arguments streamed shortly before the first audio is due."""
        await _sleep_until(self.start_s + max(0.0, self.server.first_audio_ms - 40) / 1000)
        item_id, call_id = _id("item"), _id("call")
        arguments = json.dumps({"sentiment": sentiment})
        item = {"id": item_id, "type": "function_call", "name": name, "call_id": call_id, "arguments": "",
                "status": "in_progress"}
        common = {"response_id": self.id, "item_id": item_id, "output_index": len(self.output), "call_id": call_id}
        await self.session.send({"type": "response.output_item.added", "response_id": self.id,
                                 "output_index": len(self.output), "item": item})
        for start in range(0, len(arguments), 8):
            await self.session.send({"type": "response.function_call_arguments.delta", **common,
                                     "delta": arguments[start:start + 8]})
        await self.session.send({"type": "response.function_call_arguments.done", **common, "name": name,
                                 "arguments": arguments})
        done = {**item, "arguments": arguments, "status": "completed"}
        self.output.append(done)
        await self.session.send({"type": "response.output_item.done", "response_id": self.id,
                                 "output_index": len(self.output) - 1, "item": done})

    async def _speak(self, text: str, audio: Audio) -> None:
        """The assistant item: transcript and audio deltas at the configured pace (fault 'drop' closes mid-way)."""
        item_id, index = _id("item"), len(self.output)
        item = {"id": item_id, "type": "message", "role": "assistant", "status": "in_progress",
                "content": [{"type": "output_audio", "transcript": ""}]}
        await self.session.send({"type": "response.output_item.added", "response_id": self.id,
                                 "output_index": index, "item": item})
        common = {"response_id": self.id, "item_id": item_id, "output_index": index, "content_index": 0}
        step = RATE_HZ * CHUNK_MS // 1000
        chunks = max(1, -(-len(audio.samples) // step))
        words = text.split()
        entry = {"id": item_id, "role": "assistant", "text": text, "audio_ms": audio.duration_ms}
        self.server.conversation.append(entry)
        sent_words = 0
        for chunk in range(chunks):
            await _sleep_until(self.server.due_s(self.start_s, chunk))
            if self.server.fault == "drop" and chunk == 3:
                await self.session.ws.close(1011, "dropped")
                return
            due_words = round(len(words) * (chunk + 1) / chunks)
            if due_words > sent_words:
                delta = (" " if sent_words else "") + " ".join(words[sent_words:due_words])
                await self.session.send({"type": "response.output_audio_transcript.delta", **common, "delta": delta})
                sent_words = due_words
            piece = Audio(audio.samples[chunk * step:(chunk + 1) * step], RATE_HZ)
            await self.session.send({"type": "response.output_audio.delta", **common, "delta": pcm_b64(piece)})
        await self.session.send({"type": "response.output_audio.done", **common})
        await self.session.send({"type": "response.output_audio_transcript.done", **common, "transcript": text})
        done = {**item, "status": "completed", "content": [{"type": "output_audio", "transcript": text}]}
        self.output.append(done)
        await self.session.send({"type": "response.output_item.done", "response_id": self.id,
                                 "output_index": index, "item": done})


async def _sleep_until(due_s: float) -> None:
    """Sleep until a monotonic time."""
    delay_s = due_s - now_s()
    if delay_s > 0:
        await asyncio.sleep(delay_s)

