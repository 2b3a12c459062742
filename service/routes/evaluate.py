"""Grasp quality: load capacity per direction and the minimum friction (/v1/evaluate), one grasp or many."""

from __future__ import annotations

from fastapi import Query, Request, Response
from graspopt.solver.model.spec import GraspSpec
from graspopt.solver.quality.models import EvaluateResult
from pydantic import BaseModel, Field

from .. import work
from ..compute import compute_of
from ..requests import EvaluateBatchRequest, EvaluateRequest
from .shared import BARE, GRADIENTS, BatchError, api_router, posted

router = api_router(prefix="/v1", tags=["grasp"])


class EvaluateBatchResponse(BaseModel):
    results: list[EvaluateResult | BatchError] = Field(description="One entry per spec, in order.")


@posted(router, "/evaluate", EvaluateResult, "evaluate", EvaluateRequest, GraspSpec)
async def evaluate(
    request: Request,
    directions: str | None = Query(None, description=f'"axes" (default) or the directions as JSON text, {BARE}.'),
    min_friction: bool | None = Query(None, description=f"Also find the minimum friction, {BARE}."),
    gradients: bool = GRADIENTS,
) -> Response:
    """Grasp quality: load capacity per direction (active and with every internal force free,
    side by side) and optionally the minimum friction (docs/quality.md). The body is
    ``{"spec": …, "directions": …, "min_friction": …}`` or the bare spec with the options in the query."""
    return await compute_of(request).reply(
        request, work.evaluate_one, directions=directions, min_friction=min_friction, gradients=gradients
    )


@posted(router, "/evaluate/batch", EvaluateBatchResponse, "evaluate_batch", EvaluateBatchRequest)
async def evaluate_batch(request: Request) -> Response:
    """Evaluate candidate grasps with the same directions; a bad one gets its error entry."""
    s = compute_of(request).settings
    return await compute_of(request).reply_batch(
        request, work.evaluate_batch, max_batch=s.max_batch, max_bytes=s.max_response_bytes
    )
