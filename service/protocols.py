"""uvicorn's HTTP protocol with a deadline for each request's headers (slow-client protection).

uvicorn closes idle keep-alive connections, but a client that opens a
connection and trickles its headers, or never finishes them, holds it open
forever. Here every connection, and every further request on a keep-alive
connection, must complete its headers within ``GRASPOPT_HEADER_TIMEOUT_S``
(the served app's settings); otherwise the connection is closed. (The body's
deadline is the app's: ``service.middleware.BodyLimit``.)

Only methods of uvicorn's protocol that are the interfaces it implements are
extended: asyncio's ``connection_made`` and ``connection_lost``, httptools'
parser callback ``on_headers_complete``, and ``on_response_complete``.
tests/test_robustness.py pins them on uvicorn's class.
"""

from __future__ import annotations

import asyncio

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from .settings import served_settings


class HeaderDeadlineProtocol(HttpToolsProtocol):
    """HttpToolsProtocol that closes a connection whose request headers are late."""

    _deadline: asyncio.TimerHandle | None = None

    def _arm(self) -> None:
        self._disarm()
        self._deadline = self.loop.call_later(served_settings().header_timeout_s, self._late)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def _late(self) -> None:
        self._deadline = None
        if not self.transport.is_closing():
            self.transport.close()  # no request's headers came: there is nobody to answer

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        self._arm()

    def on_headers_complete(self) -> None:
        self._disarm()  # a request's headers are complete
        super().on_headers_complete()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        if not self.transport.is_closing():
            self._arm()  # the next request on this connection gets the same deadline

    def connection_lost(self, exc: Exception | None) -> None:
        self._disarm()
        super().connection_lost(exc)
