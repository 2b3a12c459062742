"""Solving a grasp: its decomposition (/v1/analyse), its best forces (/v1/solve), and many at once."""

from __future__ import annotations

from typing import Literal

from fastapi import Request, Response
from graspopt.solver.model.result import Analysis, SolveResult
from graspopt.solver.model.spec import GraspSpec
from pydantic import BaseModel, Field

from .. import work
from ..compute import compute_of
from ..requests import BatchRequest
from .shared import BASES, FRAME, GRADIENTS, BatchError, api_router, posted

router = api_router(prefix="/v1", tags=["grasp"])


class BatchResponse(BaseModel):
    results: list[SolveResult | BatchError] = Field(description="One entry per spec, in order.")


@posted(router, "/analyse", Analysis, "analyse", GraspSpec)
async def analyse(request: Request) -> Response:
    """The active/preload decomposition of a grasp (docs/method.md, the decomposition)."""
    return await compute_of(request).reply(request, work.analyse, inline=True)


@posted(router, "/solve", SolveResult, "solve", GraspSpec)
async def solve(
    request: Request, bases: bool = BASES, frame: Literal["world", "contact"] = FRAME, gradients: bool = GRADIENTS
) -> Response:
    """The best contact forces the joints can reach, the joint displacements that produce them."""
    return await compute_of(request).reply(
        request, work.solve, inline=True, bases=bases, frame=frame, gradients=gradients
    )


@posted(router, "/solve/batch", BatchResponse, "solve_batch", BatchRequest)
async def solve_batch(request: Request, bases: bool = BASES, frame: Literal["world", "contact"] = FRAME) -> Response:
    """Solve several specs; a bad one gets its error entry and spoils nothing else."""
    s = compute_of(request).settings
    return await compute_of(request).reply_batch(
        request, work.batch, bases=bases, frame=frame, max_batch=s.max_batch, max_bytes=s.max_response_bytes
    )
