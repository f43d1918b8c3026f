"""Who may use the page: loopback is open; any other address needs a token on every request.

A robot's page can start it talking and moving, so on a network it must not be
open to whoever finds the port. The token may come as `?token=`, the
`X-Botson-Token` header, `Authorization: Bearer`, or the cookie the page gets
on first load. Requests from another site's page (a foreign Origin) are refused
even on loopback.
"""

from __future__ import annotations

import ipaddress
import os
import secrets
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any
from urllib.parse import urlsplit

from starlette.requests import HTTPConnection

from botson.errors import BotsonError

LOOPBACK_NAMES = ("localhost",)
TOKEN_COOKIE = "botson_token"
TOKEN_HEADER = "x-botson-token"

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]


class WebTokenError(BotsonError):
    """The page would be reachable from the network without a token."""


def is_loopback(host: str) -> bool:
    """True for 127.0.0.1, ::1, localhost and the rest of the loopback range."""
    if host.lower() in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_bind(host: str, token: str | None, token_env: str = "BOTSON_WEB_TOKEN") -> None:
    """Refuse to serve on a non-loopback address without a token."""
    if not is_loopback(host) and not token:
        raise WebTokenError(
            f"web.host = {host!r} is reachable from the network: set a token in ${token_env} "
            "(or bind to 127.0.0.1)"
        )


def resolve_token(host: str, token: str | None, token_env: str, generate: bool = True) -> str | None:
    """The token to require: the one given, else $token_env, else (off loopback) a new one if allowed."""
    token = token or os.environ.get(token_env) or None
    if token is None and generate and not is_loopback(host):
        token = secrets.token_urlsafe(16)
    check_bind(host, token, token_env)
    return token


def presented_token(connection: HTTPConnection) -> str:
    """The token a request carries, from the query, a header or the cookie ('' if none)."""
    bearer = connection.headers.get("authorization", "")
    return (connection.query_params.get("token")
            or connection.headers.get(TOKEN_HEADER)
            or (bearer[7:] if bearer.lower().startswith("bearer ") else "")
            or connection.cookies.get(TOKEN_COOKIE, ""))


def foreign_origin(connection: HTTPConnection) -> bool:
    """True when a browser sent a state-changing request (or a WebSocket) from another site's page."""
    origin = connection.headers.get("origin")
    if not origin:
        return False
    harmless = connection.scope["type"] == "http" and connection.scope.get("method") in ("GET", "HEAD")
    return not harmless and not _same_host(origin, connection)


def _same_host(origin: str, connection: HTTPConnection) -> bool:
    """Does the Origin header name the host the request was sent to?"""
    return urlsplit(origin).netloc == connection.headers.get("host", "")


class TokenGuard:
    """ASGI middleware: every HTTP and WebSocket request must carry the token (when one is set)."""

    def __init__(self, app: ASGIApp, token: str | None) -> None:
        self.app = app
        self.token = token

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Pass the request on, or refuse it with 401/403 (HTTP) or close code 1008 (WebSocket)."""
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        connection = HTTPConnection(scope)
        refusal = self._refusal(connection)
        if refusal:
            await _refuse(scope, receive, send, *refusal)
            return
        if self.token and scope["type"] == "http" and connection.query_params.get("token"):
            send = _with_cookie(send, self.token)
        await self.app(scope, receive, send)

    def _refusal(self, connection: HTTPConnection) -> tuple[int, str] | None:
        """(status, reason) if the request must be refused, else None."""
        if foreign_origin(connection):
            return 403, "requests from other sites are refused"
        if self.token and not secrets.compare_digest(presented_token(connection), self.token):
            return 401, "this page needs its token: open the address printed by botson (with ?token=)"
        return None


async def _refuse(scope: Scope, receive: Receive, send: Send, status: int, reason: str) -> None:
    """Answer a refused request without reaching the app."""
    if scope["type"] == "websocket":
        await receive()  # the websocket.connect message
        await send({"type": "websocket.close", "code": 1008, "reason": reason[:120]})
        return
    body = f'{{"detail": "{reason}"}}'.encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
    await send({"type": "http.response.body", "body": body})


def _with_cookie(send: Send, token: str) -> Send:
    """Wrap send so the response sets the token cookie (the page's later requests then carry it)."""
    cookie = f"{TOKEN_COOKIE}={token}; Path=/; HttpOnly; SameSite=Strict".encode()

    async def send_with_cookie(message: Message) -> None:
        if message["type"] == "http.response.start":
            message["headers"] = [*message.get("headers", []), (b"set-cookie", cookie)]
        await send(message)

    return send_with_cookie
