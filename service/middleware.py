"""ASGI middleware: security headers, JSON-only bodies (415), request-body limit (413) and
structured access logs."""

from __future__ import annotations

import asyncio
import base64
import hashlib
import json
import logging
import re
import time
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

access = logging.getLogger("graspopt.access")


async def _send_error(send: Send, status: int, message: str, field: str = "body") -> None:
    body = json.dumps({"message": f"{field}: {message}", "errors": [{"field": field, "message": message}]}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())],
        }
    )
    await send({"type": "http.response.body", "body": body})


#: Every answer: no MIME sniffing, never framed (clickjacking), no referrer sent on.
_ALWAYS = [(b"x-content-type-options", b"nosniff"), (b"x-frame-options", b"DENY"), (b"referrer-policy", b"no-referrer")]

#: What a page may load: only the service's own files, plus the inline scripts the page itself
#: carries (by hash, added per page). Styles may be inline: plotly, Swagger UI and ReDoc set them
#: from script. No framing, no forms posting anywhere, no plugins.
_PAGE_POLICY = (
    "default-src 'self'; script-src 'self'{hashes}; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
    "font-src 'self' data:; worker-src 'self' blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'none'; frame-ancestors 'none'"
)
#: Anything else (JSON, SVG plots): nothing runs or loads in it, even opened on its own.
_DATA_POLICY = b"default-src 'none'; style-src 'unsafe-inline'; frame-ancestors 'none'; sandbox"

_INLINE_SCRIPT = re.compile(rb"<script>(.*?)</script>", re.S)


def _page_policy(html: bytes) -> bytes:
    """The page policy with a hash of each of the page's inline scripts (/docs has one)."""
    hashes = "".join(
        f" 'sha256-{base64.b64encode(hashlib.sha256(code).digest()).decode()}'" for code in _INLINE_SCRIPT.findall(html)
    )
    return _PAGE_POLICY.format(hashes=hashes).encode()


class SecurityHeaders:
    """Set nosniff, no framing and a Content-Security-Policy on every answer: a page's policy
    admits its own files and its own inline scripts by hash; every other answer's runs nothing."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        start: Message | None = None
        chunks: list[bytes] = []

        async def secured(message: Message) -> None:
            nonlocal start
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                kind = next((v for k, v in headers if k.lower() == b"content-type"), b"")
                if not kind.startswith(b"text/html"):
                    headers += [*_ALWAYS, (b"content-security-policy", _DATA_POLICY)]
                    return await send({**message, "headers": headers})
                start = {**message, "headers": headers}  # a page: its policy needs its body
                return None
            if start is None:
                return await send(message)
            if message["type"] != "http.response.body":  # an extension's way to send it: no hashes then
                start["headers"] += [*_ALWAYS, (b"content-security-policy", _page_policy(b""))]
                await send(start)
                start = None
                return await send(message)
            chunks.append(message.get("body", b""))
            if message.get("more_body", False):
                return None
            html = b"".join(chunks)
            start["headers"] += [*_ALWAYS, (b"content-security-policy", _page_policy(html))]
            await send(start)
            await send({"type": "http.response.body", "body": html})

        await self.app(scope, receive, secured)


class JsonBodies:
    """Answer 415 to a POST to one of ``paths`` (the routes that take a POST) whose body is not
    declared ``application/json``: a cross-site HTML form (text/plain, urlencoded, multipart) must
    not start computations. A POST elsewhere goes on to the router's 404 or 405."""

    def __init__(self, app: ASGIApp, paths: frozenset[str]):
        self.app, self.paths = app, paths

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope.get("method") == "POST" and scope.get("path") in self.paths:
            kind = next((v for k, v in scope.get("headers", []) if k == b"content-type"), b"")
            if kind.split(b";")[0].strip().lower() != b"application/json":
                said = kind.decode("latin-1") or "none"
                return await _send_error(send, 415, f"must be application/json, got {said}", field="content-type")
        await self.app(scope, receive, send)


class BodyLimit:
    """Answer 413 to a body over ``limit`` bytes, by its Content-Length or as it streams in,
    and 408 to one that takes longer than ``timeout`` seconds to arrive.

    The body is read here, before the app sees it (bodies are small), so that
    a streamed body over the limit is refused as such, not as a parse error,
    and a client that trickles its body holds no route open.
    """

    def __init__(self, app: ASGIApp, limit: int, timeout: float = 10.0):
        self.app, self.limit, self.timeout = app, limit, timeout

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        for name, value in scope.get("headers", []):
            if name == b"content-length" and value.isdigit() and int(value) > self.limit:
                return await _send_error(send, 413, f"larger than {self.limit} bytes")
        chunks, size = [], 0
        try:  # one deadline for the whole body (a timer, not a task per message as wait_for makes)
            async with asyncio.timeout(self.timeout):
                while True:
                    message = await receive()
                    if message["type"] != "http.request":
                        break
                    chunks.append(message.get("body", b""))
                    size += len(chunks[-1])
                    if size > self.limit:
                        break
                    if not message.get("more_body", False):
                        break
        except TimeoutError:
            return await _send_error(send, 408, f"not received within {self.timeout:g} s")
        if size > self.limit:
            return await _send_error(send, 413, f"larger than {self.limit} bytes")
        body, replayed = b"".join(chunks), False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


class AccessLog:
    """One JSON line per request: method, path, status, duration."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or not access.isEnabledFor(logging.INFO):
            return await self.app(scope, receive, send)
        start = time.perf_counter()
        status = 500

        async def tracking_send(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
            await send(message)

        try:
            await self.app(scope, receive, tracking_send)
        finally:
            record: dict[str, Any] = {
                "event": "access",
                "method": scope.get("method"),
                "path": scope.get("path"),
                "status": status,
                "duration_ms": round((time.perf_counter() - start) * 1e3, 3),
            }
            access.info(json.dumps(record))
