"""Run the service with uvicorn: what ``graspopt serve`` and ``make serve`` run."""

from __future__ import annotations

import uvicorn

from .settings import settings


def run(host: str | None = None, port: int | None = None, workers: int | None = None) -> None:
    """Serve ``service.app:app``; unset arguments come from the settings."""
    uvicorn.run(
        "service.app:app",
        host=host or settings.host,
        port=port or settings.port,
        workers=workers or settings.workers,
        log_level=settings.log_level,
    )
