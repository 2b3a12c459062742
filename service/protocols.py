"""uvicorn's HTTP protocol with a deadline for each request's headers (slow-client protection).

uvicorn closes idle keep-alive connections, but a client that opens a
connection and trickles its headers, or never finishes them, holds it open
forever. Here every connection, and every further request on a keep-alive
connection, must complete its headers within ``GRASPOPT_HEADER_TIMEOUT_S``;
otherwise the connection is closed. (The body's deadline is the app's:
``service.middleware.BodyLimit``.)
"""

from __future__ import annotations

import asyncio
from typing import Any

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from .settings import get_settings

HEADER_TIMEOUT_S = get_settings().header_timeout_s


class HeaderDeadlineProtocol(HttpToolsProtocol):
    """HttpToolsProtocol that closes a connection whose request headers are late."""

    _deadline: asyncio.TimerHandle | None = None
    _waiting_for: Any = None  # the cycle current when the deadline was set

    def _arm(self) -> None:
        self._disarm()
        self._waiting_for = self.cycle
        self._deadline = self.loop.call_later(HEADER_TIMEOUT_S, self._late)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def _late(self) -> None:
        self._deadline = None
        if self.cycle is self._waiting_for and not self.transport.is_closing():
            self.transport.close()  # no request started: there is nobody to answer

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self._deadline is not None and self.cycle is not self._waiting_for:
            self._disarm()  # a new request's headers are complete

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if not self.transport.is_closing():
            self._arm()  # the next request on this connection gets the same deadline

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)
