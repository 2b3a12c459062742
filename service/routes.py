"""The endpoints: thin translations between HTTP and :mod:`service.work`.

Routes read the raw body and hand it to :mod:`service.compute`, which decides
where it is parsed, validated and solved (inline when provably small, else in
a worker process within the compute budget). So no large body is ever
validated on the event loop, and a URDF is never parsed there. The request
bodies are documented in the OpenAPI document all the same (``openapi_extra``
referring to the spec models), and the responses by their models; the test
suite, not each request, holds the results to those models.
"""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Query, Request, Response
from graspopt.solver.design.models import DesignRequest, DesignResult
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.model.result import Analysis, Scene, SolveResult
from graspopt.solver.model.spec import GraspSpec
from graspopt.solver.quality.models import EvaluateBatchRequest, EvaluateRequest, EvaluateResult
from pydantic import BaseModel, Field

from .compute import compute_of
from .errors import ErrorBody
from .responses import JSONResponse

router = APIRouter(prefix="/v1", tags=["grasp"])

_ERRORS: dict[int | str, dict[str, Any]] = {
    413: {"model": ErrorBody, "description": "Body or spec over the size limits."},
    415: {"model": ErrorBody, "description": "A body not declared application/json (field content-type)."},
    422: {"model": ErrorBody, "description": "Malformed spec: each offending field named."},
    503: {
        "model": ErrorBody,
        "description": "At capacity (retry after the Retry-After seconds), or over the compute budget.",
    },
}

Bases = Query(False, description="Include analysis.E and analysis.P in each result (they grow as l²).")


def _body(*models: type[BaseModel]) -> dict[str, Any]:
    """The OpenAPI request body of a route that reads its body itself: one model, or any of several."""
    refs = [{"$ref": f"#/components/schemas/{m.__name__}"} for m in models]
    schema = refs[0] if len(refs) == 1 else {"anyOf": refs}
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": schema}}}}


#: The options of /v1/evaluate and /v1/design when the body is the bare spec, as /v1/solve takes it.
BARE = 'with a bare spec as the body (as /v1/solve takes it); with {"spec": …} give it in the body instead'


class BatchRequest(BaseModel):
    specs: list[dict[str, Any]] = Field(description="Grasp specs, each validated on its own (a list).")


class BatchError(BaseModel):
    """A spec of the batch that was refused, with the status it would have had alone."""

    status_code: int = Field(description="The HTTP status this spec alone would get (a code: 413 or 422).")
    error: ErrorBody = Field(description="Its error body, as /v1/solve would answer it.")


class BatchResponse(BaseModel):
    results: list[SolveResult | BatchError] = Field(description="One entry per spec, in order.")


class EvaluateBatchResponse(BaseModel):
    results: list[EvaluateResult | BatchError] = Field(description="One entry per spec, in order.")


#: Models the routes refer to by name (their bodies are read raw): the app adds them to the document.
BODY_MODELS: tuple[type[BaseModel], ...] = (
    GraspSpec,
    BatchRequest,
    EvaluateRequest,
    EvaluateBatchRequest,
    DesignRequest,
)


@router.post(
    "/analyse", response_model=Analysis, operation_id="analyse", responses=_ERRORS, openapi_extra=_body(GraspSpec)
)
async def analyse(request: Request) -> Response:
    """The active/preload decomposition of a grasp (docs/method.md, the decomposition)."""
    return await compute_of(request).reply(request, "analyse")


@router.post(
    "/solve", response_model=SolveResult, operation_id="solve", responses=_ERRORS, openapi_extra=_body(GraspSpec)
)
async def solve(request: Request, bases: bool = Bases) -> Response:
    """The best contact forces the joints can reach, the joint displacements that produce them."""
    return await compute_of(request).reply(request, "solve", bases=bases)


@router.post(
    "/solve/batch",
    response_model=BatchResponse,
    operation_id="solve_batch",
    responses=_ERRORS,
    openapi_extra=_body(BatchRequest),
)
async def solve_batch(request: Request, bases: bool = Bases) -> Response:
    """Solve several specs; a bad one gets its error entry and spoils nothing else."""
    s = compute_of(request).settings
    return await compute_of(request).reply(
        request, "batch", bases=bases, max_batch=s.max_batch, max_bytes=s.max_response_bytes
    )


@router.post(
    "/evaluate",
    response_model=EvaluateResult,
    operation_id="evaluate",
    responses=_ERRORS,
    openapi_extra=_body(EvaluateRequest, GraspSpec),
)
async def evaluate(
    request: Request,
    directions: str | None = Query(None, description=f'"axes" (default) or the directions as JSON text, {BARE}.'),
    min_friction: bool | None = Query(None, description=f"Also find the minimum friction, {BARE}."),
) -> Response:
    """Grasp quality: load capacity per direction (active and with every internal force free,
    side by side) and optionally the minimum friction (docs/quality.md). The body is
    ``{"spec": …, "directions": …, "min_friction": …}`` or the bare spec with the options in the query."""
    return await compute_of(request).reply(request, "evaluate", directions=directions, min_friction=min_friction)


@router.post(
    "/evaluate/batch",
    response_model=EvaluateBatchResponse,
    operation_id="evaluate_batch",
    responses=_ERRORS,
    openapi_extra=_body(EvaluateBatchRequest),
)
async def evaluate_batch(request: Request) -> Response:
    """Evaluate candidate grasps with the same directions; a bad one gets its error entry."""
    s = compute_of(request).settings
    return await compute_of(request).reply(
        request, "evaluate_batch", max_batch=s.max_batch, max_bytes=s.max_response_bytes
    )


@router.post(
    "/design",
    response_model=DesignResult,
    operation_id="design",
    responses=_ERRORS,
    openapi_extra=_body(DesignRequest, GraspSpec),
)
async def design(
    request: Request,
    loads: str | None = Query(None, description=f"The loads as JSON text (required), {BARE}."),
    objective: Literal["max_margin", "min_preload"] | None = Query(None, description=f"max_margin (default), {BARE}."),
    margin: float | None = Query(None, description=f"The margin every contact keeps, for min_preload [N], {BARE}."),
) -> Response:
    """The one preload that makes a grasp hold across all the loads it must carry, and each
    load's answer with it (docs/design.md). The body is ``{"spec": …, "loads": …, …}`` or the bare
    spec with the options in the query."""
    return await compute_of(request).reply(request, "design", loads=loads, objective=objective, margin=margin)


@router.post("/scene", response_model=Scene, operation_id="scene", responses=_ERRORS, openapi_extra=_body(GraspSpec))
async def scene(request: Request) -> Response:
    """The grasp's geometry as drawn: contacts with unit normals, joints and limbs (for a URDF, from
    the robot's kinematics at its configuration), in the frame of the spec's positions [m]."""
    return await compute_of(request).reply(request, "scene")


_IMAGES = {
    "image/svg+xml": {"schema": {"type": "string"}},
    "image/png": {"schema": {"type": "string", "format": "binary"}},
}


@router.post(
    "/plot",
    operation_id="plot",
    response_class=Response,
    responses={200: {"content": _IMAGES, "description": "The picture."}, **_ERRORS},
    openapi_extra=_body(GraspSpec),
)
async def plot(
    request: Request,
    format: Literal["svg", "png"] = "svg",
    parts: bool = Query(False, description="Also draw each force's load / active / preload parts."),
) -> Response:
    """A picture of the solved grasp: contacts, friction cones, limbs, and each contact's force on
    the object to a stated scale (geometry and URDF forms)."""
    return await compute_of(request).reply(request, "plot", fmt=format, parts=parts)


@router.get("/examples", response_model=list[str], operation_id="list_examples")
def list_examples() -> list[str]:
    """Names of the shipped example specs (the paper's §4, the Allegro hand)."""
    return example_names()


@router.get(
    "/examples/{name}",
    response_model=GraspSpec,
    operation_id="get_example",
    responses={404: {"model": ErrorBody, "description": "No such example."}, 422: _ERRORS[422]},
)
def get_example(name: str) -> JSONResponse:
    """One shipped example spec."""
    return JSONResponse(example(name))
