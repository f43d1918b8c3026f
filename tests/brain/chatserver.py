"""A local OpenAI-style chat server that misbehaves on request, for fault tests of the remote backend.

The request's model name picks the behaviour: 'ok', 'fail500', 'flaky' (500 once, then ok),
'rate429' (429 with Retry-After once, then ok), 'rate429long' (Retry-After: 120), 'stall'
(one sentence, then silence), 'badsse' (an event that is not JSON), 'auth401' (echoes the
key back in its error, as careless servers do), 'notfound' (404), 'noschema' (400 on
json_schema response_format, fine otherwise), 'gpt-5-mini' and 'thinker' (answer like
GPT-5-family models: temperature and max_tokens refused as OpenAI refuses them; 'thinker'
is a deployment whose name does not say so), 'gpt-5.2' (takes 'none' as its effort),
'gpt-5-but-classic' (a GPT-4o deployment named like GPT-5: refuses reasoning_effort).
"""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from botson.bench.reference_server import REASONING_EFFORTS, reasoning_refusal

REPLY = '{"Sentiment": "happy", "Response": "Hello from the test server. Nice to meet you."}'


def _chunk(text: str) -> bytes:
    """One server-sent event carrying a content delta."""
    body = {"id": "c1", "object": "chat.completion.chunk", "created": 0, "model": "m",
            "choices": [{"index": 0, "delta": {"content": text}, "finish_reason": None}]}
    return f"data: {json.dumps(body)}\n\n".encode()


class ChatServer:
    """Serves /…/chat/completions on 127.0.0.1 in a thread; records every request."""

    def __init__(self, stall_s: float = 3.0) -> None:
        self.requests: list[dict[str, Any]] = []
        self.stall_s = stall_s
        self._counts: dict[str, int] = {}
        self._httpd = ThreadingHTTPServer(("127.0.0.1", 0), self._handler())
        self._httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self._httpd.server_address[1]}/v1"
        threading.Thread(target=self._httpd.serve_forever, daemon=True).start()

    def count(self, model: str) -> int:
        """How many requests asked for this model."""
        return self._counts.get(model, 0)

    def close(self) -> None:
        """Stop serving."""
        self._httpd.shutdown()
        self._httpd.server_close()

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:
                """Quiet."""

            def do_POST(self) -> None:  # noqa: N802 - http.server's name
                """Answer one chat request as its model name says."""
                body = json.loads(self.rfile.read(int(self.headers.get("content-length", 0))) or b"{}")
                server.requests.append({"path": self.path, "headers": dict(self.headers), "body": body})
                model = body.get("model", "")
                server._counts[model] = server._counts.get(model, 0) + 1
                server.behave(self, model, body, server._counts[model])

        return Handler

    def behave(self, h: BaseHTTPRequestHandler, model: str, body: dict[str, Any], n: int) -> None:
        """The behaviour for this model on its n-th request."""
        fmt = (body.get("response_format") or {}).get("type")
        if model == "fail500" or (model == "flaky" and n == 1):
            return _error(h, 500, "internal error")
        if model in ("rate429", "rate429long") and n == 1:
            return _error(h, 429, "slow down", {"Retry-After": "1" if model == "rate429" else "120"})
        if model == "auth401":
            key = h.headers.get("authorization", "")
            return _error(h, 401, f"Incorrect API key provided: {key}")
        if model == "notfound":
            return _error(h, 404, f"The model `{model}` does not exist")
        if model == "noschema" and fmt == "json_schema":
            return _error(h, 400, "response_format type json_schema is not supported by this server")
        if model in ("gpt-5-mini", "thinker", "gpt-5.2"):
            refusal = reasoning_refusal(body, ("none", *REASONING_EFFORTS) if model == "gpt-5.2" else REASONING_EFFORTS)
            if refusal:
                return _error(h, 400, refusal["error"]["message"])
        if model == "gpt-5-but-classic" and "reasoning_effort" in body:
            return _error(h, 400, "Unrecognized request argument supplied: reasoning_effort")
        _stream_head(h)
        if model == "badsse":
            h.wfile.write(b'data: {"choices": [{"delta": {"content": "Hel\n\ndata: {not json at all\n\n')
            return
        if model == "stall":
            h.wfile.write(_chunk('{"Sentiment": "serious", "Response": "The first sentence arrived fine. Then'))
            h.wfile.flush()
            time.sleep(self.stall_s)
            return
        for start in range(0, len(REPLY), 6):
            h.wfile.write(_chunk(REPLY[start:start + 6]))
        h.wfile.write(b"data: [DONE]\n\n")


def _stream_head(h: BaseHTTPRequestHandler) -> None:
    """Headers of a server-sent-events reply (closed-delimited body)."""
    h.send_response(200)
    h.send_header("Content-Type", "text/event-stream")
    h.send_header("Connection", "close")
    h.end_headers()


def _error(h: BaseHTTPRequestHandler, status: int, message: str, headers: dict[str, str] | None = None) -> None:
    """An OpenAI-style JSON error."""
    payload = json.dumps({"error": {"message": message, "type": "test", "code": status}}).encode()
    h.send_response(status)
    for name, value in (headers or {}).items():
        h.send_header(name, value)
    h.send_header("Content-Type", "application/json")
    h.send_header("Content-Length", str(len(payload)))
    h.end_headers()
    h.wfile.write(payload)
