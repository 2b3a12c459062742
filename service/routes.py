"""The endpoints: thin translations between HTTP and :mod:`solver`.

Solving is CPU-bound. A small grasp solves in a fraction of a millisecond,
less than the hop to a worker thread costs (and under the GIL a thread buys no
parallelism), so small specs are computed inline on the event loop; larger ones
and batches go to the thread pool, so that they do not stall the other
requests (``settings.inline_max_contacts``). Measured on the load test: inline
~1,100 solves/s per worker against ~650 through the pool.

Results are returned as ready JSON: the response models document them, and the
test suite (not each request) holds the results to those models.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Request, Response
from graspopt import solver
from graspopt.solver.errors import SolverError, SolverNotFound, SpecError
from graspopt.solver.examples import example, example_names
from graspopt.solver.plot import FORMATS, plot_grasp
from graspopt.solver.result import Analysis, SolveResult
from graspopt.solver.spec import GraspSpec, spec_error
from pydantic import BaseModel, Field, ValidationError
from starlette.concurrency import run_in_threadpool

from .errors import ErrorBody, error_body, error_response
from .responses import JSONResponse
from .settings import Settings

router = APIRouter(prefix="/v1", tags=["grasp"])


def app_settings(request: Request) -> Settings:
    """The settings the app was created with."""
    return request.app.state.settings


SettingsDep = Annotated[Settings, Depends(app_settings)]

_ERRORS: dict[int | str, dict[str, Any]] = {
    413: {"model": ErrorBody, "description": "Body or spec over the size limits."},
    422: {"model": ErrorBody, "description": "Malformed spec: each offending field named."},
}


class BatchRequest(BaseModel):
    specs: list[dict[str, Any]] = Field(description="Grasp specs, each validated on its own (a list).")


class BatchError(BaseModel):
    """A spec of the batch that was refused, with the status it would have had alone."""

    status_code: int = Field(description="The HTTP status this spec alone would get (a code: 413 or 422).")
    error: ErrorBody = Field(description="Its error body, as /v1/solve would answer it.")


class BatchResponse(BaseModel):
    results: list[SolveResult | BatchError] = Field(description="One entry per spec, in order.")


async def _compute(fn: Callable[[GraspSpec], dict[str, Any]], spec: GraspSpec, request: Request) -> JSONResponse:
    if len(spec.contacts) <= app_settings(request).inline_max_contacts:
        return JSONResponse(fn(spec))
    return JSONResponse(await run_in_threadpool(fn, spec))


@router.post("/analyse", response_model=Analysis, operation_id="analyse", responses=_ERRORS)
async def analyse(spec: GraspSpec, request: Request) -> JSONResponse:
    """The active/preload decomposition of a grasp (docs/method.md, the decomposition)."""
    return await _compute(solver.analyse, spec, request)


@router.post("/solve", response_model=SolveResult, operation_id="solve", responses=_ERRORS)
async def solve(spec: GraspSpec, request: Request) -> JSONResponse:
    """The best contact forces the joints can reach, the joint displacements that produce them."""
    return await _compute(solver.solve, spec, request)


def _batch_entry(data: dict[str, Any]) -> dict[str, Any]:
    try:
        # validated as a request body (no context): robot.urdf may not name server files
        return solver.solve(GraspSpec.model_validate(data))
    except ValidationError as exc:
        err = spec_error(exc)
        status, errors = (413 if err.oversized else 422), err.errors
    except SpecError as exc:
        status, errors = (413 if exc.oversized else 422), exc.errors
    except SolverNotFound as exc:
        status, errors = 422, [("solver", str(exc))]
    except SolverError as exc:
        status, errors = 422, [(exc.field, str(exc))]
    return {"status_code": status, "error": error_body(errors).model_dump()}


@router.post("/solve/batch", response_model=BatchResponse, operation_id="solve_batch", responses=_ERRORS)
def solve_batch(batch: BatchRequest, settings: SettingsDep) -> Response:
    """Solve several specs; a bad one gets its error entry and spoils nothing else."""
    if len(batch.specs) > settings.max_batch:
        return error_response(413, [("specs", f"at most {settings.max_batch} specs, got {len(batch.specs)}")])
    return JSONResponse({"results": [_batch_entry(s) for s in batch.specs]})


_IMAGES = {
    "image/svg+xml": {"schema": {"type": "string"}},
    "image/png": {"schema": {"type": "string", "format": "binary"}},
}


@router.post(
    "/plot",
    operation_id="plot",
    response_class=Response,
    responses={200: {"content": _IMAGES, "description": "The picture."}, **_ERRORS},
)
def plot(spec: GraspSpec, format: Literal["svg", "png"] = "svg") -> Response:
    """A picture of the solved grasp: contacts, friction cones, joints, and the load /
    active / preload parts of the optimal forces (geometry form only)."""
    return Response(plot_grasp(spec, format), media_type=FORMATS[format])


@router.get("/examples", response_model=list[str], operation_id="list_examples")
def list_examples() -> list[str]:
    """Names of the shipped example specs (the paper's §4)."""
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
