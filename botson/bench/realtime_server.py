"""A reference realtime model: a loopback websocket server speaking the part of OpenAI's Realtime protocol Botson uses.

It listens the way the real one does (audio appended while the person
speaks, committed, then response.create), transcribes the person with the
project's Whisper (while they pause, so the words are ready at the commit),
chooses a reply from the bench's reply table, speaks it with piper (every
reply synthesised at start, so this machine's load does not set the
model's speed), and
streams it with realistic timing: the first audio delta `first_audio_ms` after
response.create, then audio at `speed` times real time. The sentiment comes
first, as the session asked: a call of its sentiment function (in the same
response, or, with sentiment_style='tool_alone', as a response of its own, as
real models often do), or, without tools, the first word of the spoken reply.

With a script (the bench), the reply is chosen from the next scripted line
the moment the turn is committed, and Whisper's transcript follows as the
input transcription event, apart from the reply, as the API sends it.

Every event it sends is kept in `sent` (a test parses each with the SDK's
own types). `fault` makes it misbehave: 'drop' (closes mid-reply),
'unknown' (an unknown event type and a line that is not JSON before each
reply), 'no_audio' (response.created, then nothing), 'refuse_key' (401 at the
handshake), 'pcmu' (agrees to an audio format Botson did not ask for).
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
import threading
import time
import uuid
from typing import Any

import numpy as np

from botson.audio import Audio
from botson.bench.replies import DEFAULT_REPLY, REPLY_TABLE, choose_reply

RATE_HZ = 24000
"""The Realtime API's PCM rate."""
CHUNK_MS = 100
"""Audio per output delta, milliseconds."""
FAULTS = ("", "drop", "unknown", "no_audio", "refuse_key", "pcmu")
STYLES = ("tool_first", "tool_alone")
EAGER_SILENCE_MS = 250
"""Trailing quiet in the input buffer after which the server transcribes ahead of the commit."""


def _id(prefix: str) -> str:
    """An id in the API's style."""
    return f"{prefix}_{uuid.uuid4().hex[:16]}"


def pcm_b64(audio: Audio) -> str:
    """Audio as base64 PCM16 little-endian at the API's rate."""
    return base64.b64encode(audio.resampled(RATE_HZ).samples.astype("<i2").tobytes()).decode()


class RealtimeReferenceServer:
    """The server in a thread of its own; point the openai SDK at base_url."""

    def __init__(self, first_audio_ms: float = 300.0, speed: float = 2.0, fault: str = "",
                 sentiment_style: str = "tool_first", stt: Any = None, tts: Any = None, key: str = "",
                 script: tuple[str, ...] = ()) -> None:
        if fault not in FAULTS or sentiment_style not in STYLES:
            raise ValueError(f"fault must be one of {FAULTS}, sentiment_style one of {STYLES}")
        self.first_audio_ms, self.speed, self.fault, self.style = first_audio_ms, speed, fault, sentiment_style
        self.key = key
        """The key the server accepts (empty: any)."""
        self.stt, self.tts = stt, tts
        self.script = script
        """What the person says, turn by turn (the bench's utterances): the reply is chosen from it at once,
        so the model's speed does not wait on this machine's Whisper; empty: from Whisper's transcript."""
        self.scripted_turns = 0
        self._spoken: dict[tuple[str, bool], Audio] = {}
        self.sent: list[dict[str, Any]] = []
        self.received: list[dict[str, Any]] = []
        self.conversation: list[dict[str, Any]] = []
        """Items of the last session's conversation: {'id', 'role', 'text'} (truncation applied)."""
        self.sessions = 0
        self.port = 0
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._stop: asyncio.Event | None = None
        self._thread = threading.Thread(target=self._serve, name="realtime-reference", daemon=True)

    @property
    def base_url(self) -> str:
        """OpenAI-style base URL (the SDK turns it into ws://…/v1/realtime)."""
        return f"http://127.0.0.1:{self.port}/v1"

    def start(self) -> RealtimeReferenceServer:
        """Load the engines, serve in the background, return once listening."""
        self._load_engines()
        self._thread.start()
        if not self._ready.wait(10.0):
            raise RuntimeError("the realtime reference server did not start")
        return self

    def stop(self) -> None:
        """Stop serving and join the thread."""
        if self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10.0)

    def __enter__(self) -> RealtimeReferenceServer:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def _load_engines(self) -> None:
        """Whisper and piper, as the rest of the project uses them."""
        if self.stt is None:
            from botson.config import EarsConfig
            from botson.ears.stt import make_stt

            self.stt = make_stt(EarsConfig())
        if self.tts is None:
            from botson.config import VoiceConfig
            from botson.profile import load_profile
            from botson.voice.tts import make_tts

            self.tts = make_tts(VoiceConfig(tts="piper"), load_profile("botson"))
        self.stt.transcribe(Audio.silence(500))  # first inferences allocate: not in a measured turn
        self._spoken = {(text, tag): self._synthesize(text, sentiment, tag)
                        for _keys, sentiment, text in (*REPLY_TABLE, ((), *DEFAULT_REPLY))
                        for tag in (False, True)}

    def _synthesize(self, text: str, sentiment: str, with_tag: bool) -> Audio:
        """A reply's audio at the API's rate (the sentiment word first when with_tag)."""
        spoken = f"{sentiment.capitalize()}. {text}" if with_tag else text
        return self.tts.synthesize(spoken).resampled(RATE_HZ)

    def _serve(self) -> None:
        """The thread: an event loop running the websocket server until stop()."""
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._main())
        self._loop.close()

    async def _main(self) -> None:
        from websockets.asyncio.server import serve

        self._stop = asyncio.Event()
        async with serve(self._session, "127.0.0.1", 0, process_request=self._check_key,
                         max_size=None, compression=None) as server:
            self.port = next(iter(server.sockets)).getsockname()[1]
            self._ready.set()
            await self._stop.wait()

    def _check_key(self, connection: Any, request: Any) -> Any:
        """Refuse the handshake like the API does for a bad key (or always, with fault 'refuse_key')."""
        auth = request.headers.get("authorization", "") or request.headers.get("api-key", "")
        if self.fault == "refuse_key" or (self.key and self.key not in auth):
            body = json.dumps({"error": {"message": "Incorrect API key provided.", "type": "invalid_request_error",
                                         "code": "invalid_api_key"}})
            response = connection.respond(401, body)
            response.headers["Content-Type"] = "application/json"
            return response
        return None

    async def _session(self, ws: Any) -> None:
        """One connection: a session and its conversation."""
        from botson.bench.realtime_session import ReferenceSession

        self.sessions += 1
        self.conversation = []
        session = ReferenceSession(self, ws)
        with contextlib.suppress(Exception):
            await session.run()

    async def send(self, ws: Any, event: dict[str, Any]) -> None:
        """Send one server event (with an event_id) and keep it."""
        event = {"event_id": _id("event"), **event}
        self.sent.append(event)
        await ws.send(json.dumps(event))

    async def ws_send_raw(self, ws: Any, text: str) -> None:
        """Send a line as it is (a malformed event, for the fault tests)."""
        await ws.send(text)

    def transcribe(self, pcm: bytes) -> str:
        """The person's words in 24 kHz PCM16 (Whisper, in a worker thread)."""
        samples = np.frombuffer(pcm, "<i2").astype(np.int16)
        return str(self.stt.transcribe(Audio(samples, RATE_HZ).resampled(16000))).strip()

    def reply_for(self, words: str, with_tag: bool) -> tuple[str, str, Audio]:
        """(sentiment, spoken text, audio) for the person's words; with_tag speaks the sentiment first."""
        sentiment, text = choose_reply(words)
        audio = self._spoken.get((text, with_tag)) or self._synthesize(text, sentiment, with_tag)
        return sentiment, f"{sentiment.capitalize()}. {text}" if with_tag else text, audio

    def due_s(self, start_s: float, chunk: int) -> float:
        """Monotonic time of output chunk `chunk`: first audio, then at `speed` times real time."""
        return start_s + self.first_audio_ms / 1000 + chunk * CHUNK_MS / 1000 / self.speed


def now_s() -> float:
    """Monotonic seconds."""
    return time.monotonic()
