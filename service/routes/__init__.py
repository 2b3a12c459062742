"""The endpoints, one module per resource: thin translations between HTTP and :mod:`service.work`.

Routes read the raw body and hand it, with the work function that answers it, to
:mod:`service.compute`, which decides where it is parsed, validated and solved (inline when
provably small, else in a worker process within the compute budget). So no large body is ever
validated on the event loop, and a URDF is never parsed there. The request bodies are documented
in the OpenAPI document all the same (``openapi_extra`` referring to the spec models), and the
responses by their models; the test suite, not each request, holds the results to those models.
"""

from __future__ import annotations

from fastapi import APIRouter
from graspopt.solver.model.spec import GraspSpec
from pydantic import BaseModel

from ..requests import BatchRequest, DesignRequest, EvaluateBatchRequest, EvaluateRequest
from . import design, evaluate, examples, pictures, solve, viewer

#: The API's routers, in the order of the OpenAPI document; the viewer page's last.
ROUTERS: tuple[APIRouter, ...] = (
    solve.router,
    evaluate.router,
    design.router,
    pictures.router,
    examples.router,
    viewer.router,
)

#: Models the routes refer to by name (their bodies are read raw): the app adds them to the document.
BODY_MODELS: tuple[type[BaseModel], ...] = (
    GraspSpec,
    BatchRequest,
    EvaluateRequest,
    EvaluateBatchRequest,
    DesignRequest,
)
