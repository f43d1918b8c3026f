"""The reference model with faults on request: the model rows of the fault matrix, for tests and the soak.

`FaultServer` is the loopback reference model (botson.bench.reference_server)
whose next requests can misbehave the way cloud models do: `fail_next("http429")`
for one request, or `FaultServer(fault_rate=0.1, seed=1)` for a seeded share of
them. A fault is one of MODEL_FAULTS; "down" is the only one that is not an HTTP
answer (the connection is closed before any reply, as a server that has gone
away does).
"""

from __future__ import annotations

import json
import random
import threading
import time
from collections import deque
from datetime import UTC, datetime, timedelta
from typing import Any

from botson.bench.reference_server import ReferenceServer, _ChatHandler

MODEL_FAULTS = ("down", "drop", "http429", "http500", "stall", "stall_start", "garbage", "endless", "wrong_language",
                "refuse_key")
"""Faults a request can meet, in the order of docs/reliability.md."""
DROP_AFTER = '{"Sentiment": "happy", "Response": "I was about to tell you'
"""What a dropped connection delivers before it breaks (no sentence finished)."""
STALL_AFTER = '{"Sentiment": "serious", "Response": "Here is the first sentence. And then'
"""What a stalled stream delivers before it goes silent (one sentence finished)."""
GARBAGE = "<|im_start|>assistant Sentiment=happy;;; Response => ok ok {{ }} ]]"
"""Output that is not the reply schema at all."""
WRONG_LANGUAGE = '{"Sentiment": "happy", "Response": "很高兴见到你。今天我们一起玩吧。"}'
"""A reply in a language (and script) the English voices cannot read."""
ENDLESS_WORD = "and again "
"""The endless reply repeats this until the client stops reading."""


class FaultServer(ReferenceServer):
    """The reference model; each request may meet a fault (queued with fail_next, or drawn at fault_rate)."""

    def __init__(self, ttft_ms: float = 50.0, tokens_per_s: float = 200.0, *, fault_rate: float = 0.0,
                 seed: int = 0, faults: tuple[str, ...] = MODEL_FAULTS, stall_s: float = 30.0,
                 retry_after_s: float = 1.0) -> None:
        unknown = [f for f in faults if f not in MODEL_FAULTS]
        if unknown or not 0.0 <= fault_rate <= 1.0:
            raise ValueError(f"faults {unknown} / fault_rate {fault_rate}: allowed faults are "
                             f"{', '.join(MODEL_FAULTS)} and a rate from 0 to 1")
        super().__init__(ttft_ms=ttft_ms, tokens_per_s=tokens_per_s)
        self.fault_rate, self.faults = fault_rate, faults
        self.stall_s, self.retry_after_s = stall_s, retry_after_s
        self.met: list[str] = []
        """Every fault served, in order (tests and the soak read it)."""
        self.refused: list[str] = []
        """The Authorization header of every request refused with refuse_key (the canary test reads it)."""
        self._queued: deque[str] = deque()
        self._random = random.Random(seed)
        self._lock = threading.Lock()
        self._httpd.RequestHandlerClass = _handler_for(self)

    def fail_next(self, fault: str, times: int = 1) -> None:
        """The next `times` requests meet this fault."""
        if fault not in MODEL_FAULTS:
            raise ValueError(f"fault {fault!r}: allowed values are {', '.join(MODEL_FAULTS)}")
        with self._lock:
            self._queued.extend([fault] * times)

    def take_fault(self) -> str | None:
        """The fault for the request being served now, or None for a healthy answer."""
        with self._lock:
            if self._queued:
                fault: str | None = self._queued.popleft()
            elif self.fault_rate and self._random.random() < self.fault_rate:
                fault = self._random.choice(self.faults)
            else:
                fault = None
            if fault:
                self.met.append(fault)
            return fault


def _handler_for(server: FaultServer) -> type[_ChatHandler]:
    """A handler class bound to one FaultServer."""

    class Handler(_FaultHandler):
        reference = server

    return Handler


class _FaultHandler(_ChatHandler):
    """The reference model's handler, misbehaving when the server says so."""

    reference: FaultServer

    def do_POST(self) -> None:  # noqa: N802 - stdlib name
        """Serve the request, or the fault the server picked for it."""
        fault = self.reference.take_fault() if self.path.rstrip("/").endswith("/chat/completions") else None
        if fault is None:
            super().do_POST()
            return
        self.rfile.read(int(self.headers.get("Content-Length", "0")))
        getattr(self, f"_fault_{fault}")()

    def _fault_down(self) -> None:
        """Hang up without a word (a server that went away)."""
        self.close_connection = True
        self.connection.close()

    def _fault_http429(self) -> None:
        self._error(429, "rate limited", {"Retry-After": f"{self.reference.retry_after_s:g}"})

    def _fault_http500(self) -> None:
        self._error(500, "internal server error")

    def _fault_refuse_key(self) -> None:
        """401, quoting the key back as careless servers do (the robot must never repeat it)."""
        self.reference.refused.append(self.headers.get("Authorization", ""))
        self._error(401, f"Incorrect API key provided: {self.headers.get('Authorization', '')}")

    def _fault_drop(self) -> None:
        """Start streaming, then break the connection mid-reply."""
        self._stream_start()
        self._deltas(DROP_AFTER)
        self.close_connection = True
        self.connection.close()

    def _fault_stall(self) -> None:
        """Stream one sentence, then go silent for stall_s (then hang up)."""
        self._stream_start()
        self._deltas(STALL_AFTER)
        time.sleep(self.reference.stall_s)
        self.close_connection = True

    def _fault_stall_start(self) -> None:
        """Send the headers, then nothing for stall_s (then hang up)."""
        self._stream_start()
        time.sleep(self.reference.stall_s)
        self.close_connection = True

    def _fault_garbage(self) -> None:
        self._whole_stream(GARBAGE)

    def _fault_wrong_language(self) -> None:
        self._whole_stream(WRONG_LANGUAGE)

    def _fault_endless(self) -> None:
        """A reply that never ends (ignores max_tokens) until the client stops reading."""
        self._stream_start()
        self._deltas('{"Sentiment": "dance", "Response": "Let us sing. ')
        try:
            for _ in range(100_000):
                self._deltas(ENDLESS_WORD)
                time.sleep(0.002)
        except OSError:
            pass
        self.close_connection = True

    def _whole_stream(self, text: str) -> None:
        """A normal-looking stream that carries this text, then [DONE]."""
        self._stream_start()
        self._deltas(text)
        self._chunk(b"data: [DONE]\n\n")
        self._chunk(b"")

    def _stream_start(self) -> None:
        """The headers of a streamed (chunked SSE) answer."""
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Transfer-Encoding", "chunked")
        self.end_headers()

    def _deltas(self, text: str) -> None:
        """Text as content deltas of a few characters each."""
        for start in range(0, len(text), 8):
            payload = {"id": "fault", "object": "chat.completion.chunk", "created": 0, "model": "fault",
                       "choices": [{"index": 0, "delta": {"content": text[start:start + 8]},
                                    "finish_reason": None}]}
            self._chunk(f"data: {json.dumps(payload)}\n\n".encode())

    def _error(self, status: int, message: str, headers: dict[str, str] | None = None) -> None:
        """An OpenAI-style JSON error."""
        data = json.dumps({"error": {"message": message, "type": "fault", "code": status}}).encode()
        self.send_response(status)
        for name, value in (headers or {}).items():
            self.send_header(name, value)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)


def server_info(server: FaultServer) -> dict[str, Any]:
    """What the fault server served, for reports: fault → count."""
    counts: dict[str, int] = {}
    for fault in server.met:
        counts[fault] = counts.get(fault, 0) + 1
    return counts


class VoiceFault(RuntimeError):
    """The voice engine failed on a sentence (injected)."""


class FlakyVoice:
    """A voice engine that fails on chosen sentences: fail_next(n), or a seeded share of them."""

    def __init__(self, voice: Any, fault_rate: float = 0.0, seed: int = 0) -> None:
        self.voice, self.fault_rate = voice, fault_rate
        self.name = getattr(voice, "name", "voice")
        self.failed = 0
        """Sentences failed so far."""
        self._queued = 0
        self._random = random.Random(seed)
        self._lock = threading.Lock()

    def fail_next(self, sentences: int = 1) -> None:
        """The next `sentences` syntheses fail."""
        with self._lock:
            self._queued += sentences

    def synthesize(self, text: str) -> Any:
        """The voice's audio, or VoiceFault."""
        with self._lock:
            fail = self._queued > 0 or (self.fault_rate > 0 and self._random.random() < self.fault_rate)
            self._queued = max(0, self._queued - 1)
            self.failed += fail
        if fail:
            raise VoiceFault(f"voice fault injected on {text[:30]!r}")
        return self.voice.synthesize(text)


class RecogniserFault(RuntimeError):
    """The speech recogniser failed (injected)."""


class FlakyRecogniser:
    """A speech recogniser that raises on its next calls: fail_next(n)."""

    def __init__(self, stt: Any) -> None:
        self.stt = stt
        self.name = getattr(stt, "name", "stt")
        self._queued = 0
        self._lock = threading.Lock()

    def fail_next(self, calls: int = 1) -> None:
        """The next `calls` transcriptions raise."""
        with self._lock:
            self._queued += calls

    def transcribe(self, audio: Any) -> str:
        """The recogniser's text, or RecogniserFault."""
        with self._lock:
            fail, self._queued = self._queued > 0, max(0, self._queued - 1)
        if fail:
            raise RecogniserFault("recogniser fault injected")
        return str(self.stt.transcribe(audio))


class JumpingClock:
    """A wall clock (for Recorder(wall_clock=...)) that jumps on request, as NTP steps a Pi with no real-time clock."""

    def __init__(self) -> None:
        self.offset_s = 0.0

    def jump(self, seconds: float) -> None:
        """Set the clock forward (positive) or back (negative) by seconds."""
        self.offset_s += seconds

    def __call__(self) -> datetime:
        """The machine's UTC time plus every jump so far."""
        return datetime.now(UTC) + timedelta(seconds=self.offset_s)
