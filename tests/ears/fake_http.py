"""A local HTTP server standing in for cloud speech APIs: tests set its reply and read what it received."""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any


@dataclass
class Received:
    """One request the server got."""

    method: str
    path: str
    headers: dict[str, str]
    body: bytes


@dataclass
class FakeSpeechServer:
    """Serves one canned reply to every POST; records requests. Verbs: reply_json, reply_text, fail."""

    status: int = 200
    content_type: str = "application/json"
    body: bytes = b"{}"
    received: list[Received] = field(default_factory=list)

    def reply_json(self, payload: Any) -> None:
        """Answer with this JSON."""
        self.status, self.content_type, self.body = 200, "application/json", json.dumps(payload).encode()

    def reply_text(self, text: str, content_type: str = "application/json") -> None:
        """Answer with raw text (Google's line-delimited JSON)."""
        self.status, self.content_type, self.body = 200, content_type, text.encode()

    def reply_bytes(self, data: bytes, content_type: str) -> None:
        """Answer with raw bytes (audio)."""
        self.status, self.content_type, self.body = 200, content_type, data

    def fail(self, status: int = 500) -> None:
        """Answer with an HTTP error."""
        self.status, self.content_type, self.body = status, "application/json", b'{"error": "boom"}'

    def start(self) -> str:
        """Serve on a free local port in a thread; returns the base URL."""
        fake = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:  # noqa: N802 - the http.server hook name
                length = int(self.headers.get("Content-Length", 0))
                fake.received.append(Received("POST", self.path, dict(self.headers), self.rfile.read(length)))
                self.send_response(fake.status)
                self.send_header("Content-Type", fake.content_type)
                self.send_header("Content-Length", str(len(fake.body)))
                self.end_headers()
                self.wfile.write(fake.body)

            def log_message(self, *args: Any) -> None:
                """Quiet."""

        self._server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        threading.Thread(target=self._server.serve_forever, daemon=True).start()
        return f"http://127.0.0.1:{self._server.server_address[1]}"

    def stop(self) -> None:
        """Shut the server down."""
        self._server.shutdown()
        self._server.server_close()
