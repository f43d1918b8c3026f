"""A reference cloud model: a loopback HTTP server speaking OpenAI chat completions (SSE streaming too).

Benchmarks need a cloud model whose speed does not change from run to run, so
this one answers after a fixed time to first token and streams at a fixed
token rate (defaults: 250 ms and 60 tokens/s, about what GPT-4o-class APIs
give). Replies are realistic, chosen from the person's words, in the form the
request asks: JSON, or the tagged `sentiment|text` (replies.py).
It runs in a thread, so it costs the benchmarked event loop nothing.

    with ReferenceServer(ttft_ms=250, tokens_per_s=60) as server:
        client = openai.OpenAI(base_url=server.base_url, api_key="none")

With reasoning=True it answers like a GPT-5-family model: `temperature` and
`max_tokens` are refused with OpenAI's 400s, `max_completion_tokens` and
`reasoning_effort` (one of REASONING_EFFORTS) are taken.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
import uuid
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from botson.bench.replies import asked_format, reply_text, tokenize

DEFAULT_TTFT_MS = 250.0
DEFAULT_TOKENS_PER_S = 60.0
MODEL_NAME = "botson-reference"
REASONING_EFFORTS = ("minimal", "low", "medium", "high")
"""Efforts a GPT-5 model accepts (GPT-5.1 and later also take 'none')."""


def reasoning_refusal(body: dict[str, Any], efforts: tuple[str, ...] = REASONING_EFFORTS) -> dict[str, Any] | None:
    """OpenAI's 400 error body for a request a reasoning model refuses, or None when it is acceptable."""
    def error(message: str, param: str, code: str) -> dict[str, Any]:
        return {"error": {"message": message, "type": "invalid_request_error", "param": param, "code": code}}

    if "max_tokens" in body:
        return error("Unsupported parameter: 'max_tokens' is not supported with this model. "
                     "Use 'max_completion_tokens' instead.", "max_tokens", "unsupported_parameter")
    if "temperature" in body and body["temperature"] != 1:
        return error(f"Unsupported value: 'temperature' does not support {body['temperature']} with this model. "
                     "Only the default (1) value is supported.", "temperature", "unsupported_value")
    effort = body.get("reasoning_effort")
    if effort is not None and effort not in efforts:
        listed = ", ".join(f"'{e}'" for e in efforts)
        return error(f"Unsupported value: 'reasoning_effort' does not support '{effort}' with this model. "
                     f"Supported values are: {listed}.", "reasoning_effort", "unsupported_value")
    return None


def _last_user_text(messages: list[dict[str, Any]]) -> str:
    """The content of the last user message ('' if none)."""
    for message in reversed(messages):
        if message.get("role") == "user":
            content = message.get("content", "")
            if isinstance(content, list):  # content parts
                return " ".join(str(p.get("text", "")) for p in content if isinstance(p, dict))
            return str(content)
    return ""


def _image_types(messages: list[dict[str, Any]]) -> list[str]:
    """Media types of the image_url content parts in the messages ('data:image/jpeg;...' → 'image/jpeg')."""
    found = []
    for message in messages:
        content = message.get("content")
        for part in content if isinstance(content, list) else []:
            if isinstance(part, dict) and part.get("type") == "image_url":
                url = str((part.get("image_url") or {}).get("url", ""))
                found.append(url[5:].split(";")[0] if url.startswith("data:") else "url")
    return found


class ReferenceServer:
    """The server: start() or `with`, then point an OpenAI client at base_url."""

    def __init__(self, ttft_ms: float = DEFAULT_TTFT_MS, tokens_per_s: float = DEFAULT_TOKENS_PER_S,
                 host: str = "127.0.0.1", port: int = 0, reasoning: bool = False, reply_tokens_max: int = 0) -> None:
        if ttft_ms < 0 or tokens_per_s <= 0 or reply_tokens_max < 0:
            raise ValueError("ttft_ms must be >= 0, tokens_per_s > 0 and reply_tokens_max >= 0")
        self.ttft_ms, self.tokens_per_s = ttft_ms, tokens_per_s
        self.reply_tokens_max = reply_tokens_max
        """The server's own cap on a reply's tokens (as llama.cpp's --n-predict; 0: none). A reply cut by it or
        by the request's max_tokens ends with finish_reason 'length', as OpenAI's do."""
        self.reasoning = reasoning
        """Answer like a GPT-5-family model (see reasoning_refusal)."""
        self.requests: list[dict[str, Any]] = []
        """Every request body received, in order (tests read it)."""
        self.images: list[str] = []
        """The media type of every image content part received (brain.vision sends one a turn)."""
        self._httpd = _QuietServer((host, port), _handler_for(self))
        self._httpd.daemon_threads = True
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The TCP port it listens on (a free one when port=0)."""
        return int(self._httpd.server_address[1])

    @property
    def base_url(self) -> str:
        """OpenAI-style base URL, e.g. http://127.0.0.1:PORT/v1."""
        return f"http://127.0.0.1:{self.port}/v1"

    def start(self) -> ReferenceServer:
        """Serve in a background thread."""
        self._thread = threading.Thread(target=self._httpd.serve_forever, kwargs={"poll_interval": 0.5},
                                        name="reference-server", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and free the port."""
        self._httpd.shutdown()
        self._httpd.server_close()

    def __enter__(self) -> ReferenceServer:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def plan(self, body: dict[str, Any]) -> tuple[list[str], str]:
        """The tokens of the reply to one request (max_tokens and reply_tokens_max honoured), and its
        finish_reason: 'length' when one of them cut it, else 'stop'."""
        self.requests.append(body)
        self.images.extend(_image_types(body.get("messages", [])))
        tokens = tokenize(reply_text(_last_user_text(body.get("messages", [])), asked_format(body)))
        limits = [int(n) for n in (body.get("max_tokens") or body.get("max_completion_tokens"),
                                   self.reply_tokens_max) if n]
        limit = min(limits, default=len(tokens))
        return tokens[:limit], "length" if limit < len(tokens) else "stop"

    def token_due_s(self, start_s: float, index: int) -> float:
        """Monotonic time at which token `index` is due: TTFT, then one every 1/rate s."""
        return start_s + self.ttft_ms / 1000.0 + index / self.tokens_per_s


class _QuietServer(ThreadingHTTPServer):
    """A threading HTTP server that does not print a traceback when a client hangs up."""

    def handle_error(self, request: Any, client_address: Any) -> None:
        """Ignore dropped connections (a client closing its keep-alive socket); report the rest."""
        if isinstance(sys.exc_info()[1], ConnectionError):
            return
        super().handle_error(request, client_address)


def _handler_for(server: ReferenceServer) -> type[BaseHTTPRequestHandler]:
    """A request handler class bound to one ReferenceServer."""

    class Handler(_ChatHandler):
        reference = server

    return Handler


class _ChatHandler(BaseHTTPRequestHandler):
    """POST /v1/chat/completions (stream or not), GET /v1/models."""

    protocol_version = "HTTP/1.1"
    reference: ReferenceServer

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - stdlib signature
        """Quiet: a benchmark must not print a line per request."""

    def do_GET(self) -> None:  # noqa: N802 - stdlib name
        """The model list (clients sometimes check it)."""
        if self.path.rstrip("/").endswith("/models"):
            self._send_json(200, {"object": "list", "data": [
                {"id": MODEL_NAME, "object": "model", "created": 0, "owned_by": "botson"}]})
        else:
            self._send_json(404, {"error": {"message": f"no route {self.path}", "type": "not_found"}})

    def do_POST(self) -> None:  # noqa: N802 - stdlib name
        """A chat completion, streamed as SSE when the body says stream: true."""
        start_s = time.monotonic()
        if not self.path.rstrip("/").endswith("/chat/completions"):
            self._send_json(404, {"error": {"message": f"no route {self.path}", "type": "not_found"}})
            return
        try:
            length = int(self.headers.get("Content-Length", "0"))
            body = json.loads(self.rfile.read(length) or b"{}")
        except (ValueError, json.JSONDecodeError):
            self._send_json(400, {"error": {"message": "body is not JSON", "type": "invalid_request_error"}})
            return
        refusal = reasoning_refusal(body) if self.reference.reasoning else None
        if refusal:
            self.reference.requests.append(body)
            self._send_json(400, refusal)
            return
        tokens, finish_reason = self.reference.plan(body)
        if body.get("stream"):
            self._stream(body, tokens, start_s, finish_reason)
        else:
            self._whole(body, tokens, start_s, finish_reason)

    def _whole(self, body: dict[str, Any], tokens: list[str], start_s: float, finish_reason: str) -> None:
        """Non-streaming: wait as long as generating every token takes, then one JSON."""
        _sleep_until(self.reference.token_due_s(start_s, max(0, len(tokens) - 1)))
        self._send_json(200, {
            "id": f"chatcmpl-{uuid.uuid4().hex[:12]}", "object": "chat.completion", "created": int(time.time()),
            "model": body.get("model", MODEL_NAME),
            "choices": [{"index": 0, "finish_reason": finish_reason,
                         "message": {"role": "assistant", "content": "".join(tokens)}}],
            "usage": _usage(body, tokens),
        })

    def _stream(self, body: dict[str, Any], tokens: list[str], start_s: float, finish_reason: str) -> None:
        """SSE: a chunk per token at the configured pace, a chunk with the finish_reason, then [DONE]."""
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-cache")
        self.send_header("Transfer-Encoding", "chunked")
        self.end_headers()
        meta = {"id": f"chatcmpl-{uuid.uuid4().hex[:12]}", "object": "chat.completion.chunk",
                "created": int(time.time()), "model": body.get("model", MODEL_NAME)}
        try:
            for index, token in enumerate(tokens):
                _sleep_until(self.reference.token_due_s(start_s, index))
                delta = {"role": "assistant", "content": token} if index == 0 else {"content": token}
                self._event({**meta, "choices": [{"index": 0, "delta": delta, "finish_reason": None}]})
            self._event({**meta, "choices": [{"index": 0, "delta": {}, "finish_reason": finish_reason}]})
            if (body.get("stream_options") or {}).get("include_usage"):
                self._event({**meta, "choices": [], "usage": _usage(body, tokens)})
            self._chunk(b"data: [DONE]\n\n")
            self._chunk(b"")
        except (BrokenPipeError, ConnectionResetError):
            self.close_connection = True  # the client stopped reading (barge-in): fine

    def _event(self, payload: dict[str, Any]) -> None:
        """One SSE data line."""
        self._chunk(f"data: {json.dumps(payload)}\n\n".encode())

    def _chunk(self, data: bytes) -> None:
        """One HTTP/1.1 chunk (empty data ends the body), flushed at once."""
        self.wfile.write(f"{len(data):X}\r\n".encode() + data + b"\r\n")
        self.wfile.flush()

    def _send_json(self, status: int, payload: dict[str, Any]) -> None:
        """A whole JSON response."""
        data = json.dumps(payload).encode()
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)


def _usage(body: dict[str, Any], tokens: list[str]) -> dict[str, int]:
    """Token counts in OpenAI's shape (prompt estimated at 4 characters a token)."""
    prompt_chars = sum(len(str(m.get("content", ""))) for m in body.get("messages", []))
    prompt = max(1, prompt_chars // 4)
    return {"prompt_tokens": prompt, "completion_tokens": len(tokens), "total_tokens": prompt + len(tokens)}


def _sleep_until(due_s: float) -> None:
    """Sleep until a monotonic time (no drift across tokens)."""
    delay_s = due_s - time.monotonic()
    if delay_s > 0:
        time.sleep(delay_s)


def main(argv: list[str] | None = None) -> int:
    """Run the server in the foreground: python -m botson.bench.reference_server --port 8000."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--port", type=int, default=0)
    parser.add_argument("--ttft-ms", type=float, default=DEFAULT_TTFT_MS)
    parser.add_argument("--tokens-per-s", type=float, default=DEFAULT_TOKENS_PER_S)
    parser.add_argument("--reasoning", action="store_true", help="answer like a GPT-5-family model")
    args = parser.parse_args(argv)
    server = ReferenceServer(args.ttft_ms, args.tokens_per_s, port=args.port, reasoning=args.reasoning).start()
    print(f"reference model at {server.base_url} (model {MODEL_NAME}); Ctrl-C stops", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
