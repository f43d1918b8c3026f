"""How much the page's server takes from one client: request bodies and WebSocket messages are capped.

A typed message is a sentence or two; a 100 MB POST must not be read into
memory, and a 5,000-word "message" must not be spoken for ten minutes.
"""

from __future__ import annotations

from botson.web.auth import ASGIApp, Receive, Scope, Send

MAX_BODY_BYTES = 64 * 1024
"""Largest HTTP request body, bytes (refused with 413 before it is read)."""
MAX_SAY_CHARS = 2000
"""Longest typed message, characters (refused with 413)."""
MAX_WS_MESSAGE_BYTES = 64 * 1024
"""Largest WebSocket message a page may send (the connection is closed with 1009)."""


class BodyLimit:
    """ASGI middleware: refuse an HTTP request whose body is over MAX_BODY_BYTES (declared or streamed)."""

    def __init__(self, app: ASGIApp, max_bytes: int = MAX_BODY_BYTES) -> None:
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Pass the request on with a counting receive; 413 at once when Content-Length says too much."""
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = dict(scope.get("headers") or []).get(b"content-length", b"0")
        if declared.isdigit() and int(declared) > self.max_bytes:
            await self._refuse(send)
            return
        seen = 0

        async def counting_receive() -> dict:
            nonlocal seen
            message = await receive()
            seen += len(message.get("body", b""))
            if seen > self.max_bytes:
                raise BodyTooLarge
            return dict(message)

        try:
            await self.app(scope, counting_receive, send)
        except BodyTooLarge:
            await self._refuse(send)

    async def _refuse(self, send: Send) -> None:
        """413 with a one-line reason."""
        body = f'{{"detail": "request body over {self.max_bytes} bytes"}}'.encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


class BodyTooLarge(Exception):
    """A streamed request body went over the limit."""
