"""The shipped example specs (/v1/examples)."""

from __future__ import annotations

from fastapi import APIRouter
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.model.spec import GraspSpec

from ..errors import ErrorBody
from ..responses import JSONResponse
from .shared import ERRORS

router = APIRouter(prefix="/v1", tags=["grasp"])


@router.get("/examples", response_model=list[str], operation_id="list_examples")
def list_examples() -> list[str]:
    """Names of the shipped example specs (the paper's §4, the Allegro hand, MuJoCo scenes)."""
    return example_names(well_formed=True)


@router.get(
    "/examples/{name}",
    response_model=GraspSpec,
    operation_id="get_example",
    responses={404: {"model": ErrorBody, "description": "No such example."}, 422: ERRORS[422]},
)
def get_example(name: str) -> JSONResponse:
    """One shipped example spec."""
    return JSONResponse(example(name, well_formed=True))
