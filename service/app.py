"""The FastAPI application: ``service.app:app`` is what uvicorn serves."""

from __future__ import annotations

import logging
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib.metadata import version
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.responses import JSONResponse, Response
from fastapi.routing import APIRoute
from fastapi_offline import FastAPIOffline
from graspopt.solver import cache
from graspopt.solver.kernels import hold_blas_to_one_thread

from . import compute, errors, work
from .middleware import AccessLog, BodyLimit, JsonBodies, SecurityHeaders
from .routes import BODY_MODELS, ROUTERS
from .settings import Settings, get_settings, served_settings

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


def _document(app: FastAPI) -> dict[str, Any]:
    """The OpenAPI document, with the models of the bodies the routes read themselves."""
    if app.openapi_schema is None:
        doc = get_openapi(title=app.title, version=app.version, description=app.description, routes=app.routes)
        schemas = doc.setdefault("components", {}).setdefault("schemas", {})
        for model in BODY_MODELS:
            schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
            schemas.update(schema.pop("$defs", {}))
            schemas[model.__name__] = schema
        app.openapi_schema = dict(sorted(doc.items()))
    return app.openapi_schema


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    _configure_logging(settings)
    cache.shared.resize(settings.cache_bytes)
    work.max_components = settings.max_components
    workers = compute.create(settings)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        hold_blas_to_one_thread()  # the serving process is graspopt's: its matrices are small
        workers.warm()
        yield
        workers.close()

    # /docs and /redoc with their assets served from the installed fastapi-offline package:
    # a robot network without internet still gets the documentation pages
    app = FastAPIOffline(
        title="graspopt",
        version=VERSION,
        description="Grasp force optimisation for whole-limb manipulation: the internal forces the joints "
        "control (Bicchi's active subspace), the best contact forces they can reach, and the joint "
        "reference displacements that produce them. SI units throughout.",
        lifespan=lifespan,
        separate_input_output_schemas=False,
    )
    app.state.settings = settings
    app.state.compute = workers
    for router in ROUTERS:
        app.include_router(router)
    errors.install(app)
    app.openapi = lambda: _document(app)  # type: ignore[method-assign]

    @app.get("/healthz", operation_id="healthz", tags=["ops"])
    async def healthz() -> dict[str, str]:
        """Liveness: the process answers."""
        return {"status": "ok", "version": VERSION}

    @app.get("/readyz", operation_id="readyz", tags=["ops"], responses={503: {"description": "Still starting."}})
    async def readyz() -> Response:
        """Readiness: the worker processes have started, so that a request that needs one is not
        queued behind their start-up (a second or two, on CPU the small solves then share). 503
        until then: a load balancer sends traffic once this answers 200."""
        ready = workers.ready
        body = {"status": "ready" if ready else "starting", "version": VERSION}
        return JSONResponse(body, status_code=200 if ready else 503)

    app.add_middleware(BodyLimit, limit=settings.max_body_bytes, timeout=settings.body_timeout_s)
    posts = frozenset(
        r.path for router in ROUTERS for r in router.routes if isinstance(r, APIRoute) and "POST" in (r.methods or ())
    )
    app.add_middleware(JsonBodies, paths=posts)  # before the body is read: a form's body is not worth reading
    app.add_middleware(SecurityHeaders)  # on every answer, the 4xx of the two above included
    app.add_middleware(AccessLog)  # outermost: logs the 413s and 415s too
    return app


app = create_app(served_settings())
