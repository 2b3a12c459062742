"""Run the service with uvicorn: what ``graspopt serve``, ``make serve`` and the Dockerfile run."""

from __future__ import annotations

import uvicorn

from .protocols import HeaderDeadlineProtocol
from .settings import served_settings


def run(host: str | None = None, port: int | None = None, workers: int | None = None) -> None:
    """Serve ``service.app:app``; arguments left out come from the settings (environment)."""
    s = served_settings()
    uvicorn.run(
        "graspopt.service.app:app",
        host=host or s.host,
        port=port or s.port,
        workers=workers or s.workers,
        log_level=s.log_level,
        access_log=False,  # ours is structured: service.middleware.AccessLog
        http=HeaderDeadlineProtocol,  # slow clients: a deadline for every request's headers
        limit_concurrency=s.max_connections,  # beyond it, uvicorn answers 503
        timeout_graceful_shutdown=s.graceful_shutdown_s,
    )
