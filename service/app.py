"""The FastAPI application: ``service.app:app`` is what uvicorn serves."""

from __future__ import annotations

import logging
import sys
from importlib.metadata import version

from fastapi import FastAPI
from fastapi_offline import FastAPIOffline

from . import errors
from .middleware import AccessLog, BodyLimit
from .routes import router
from .settings import Settings, get_settings

VERSION = version("graspopt")


def _configure_logging(settings: Settings) -> None:
    log = logging.getLogger("graspopt")
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))  # access lines are JSON already
        log.addHandler(handler)
        log.propagate = False
    log.setLevel(settings.log_level.upper())
    logging.getLogger("graspopt.access").disabled = not settings.access_log


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    _configure_logging(settings)
    # /docs and /redoc with their assets served from the installed fastapi-offline package:
    # a robot network without internet still gets the documentation pages
    app = FastAPIOffline(
        title="graspopt",
        version=VERSION,
        description="Grasp force optimisation for whole-limb manipulation: the internal forces the joints "
        "control (Bicchi's active subspace), the best contact forces they can reach, and the joint "
        "reference displacements that produce them. SI units throughout.",
    )
    app.state.settings = settings
    app.include_router(router)
    errors.install(app)

    @app.get("/healthz", operation_id="healthz", tags=["ops"])
    async def healthz() -> dict[str, str]:
        """Liveness: the process answers."""
        return {"status": "ok", "version": VERSION}

    app.add_middleware(BodyLimit, limit=settings.max_body_bytes)
    app.add_middleware(AccessLog)  # outermost: logs the 413s too
    return app


app = create_app()
