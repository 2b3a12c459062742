"""Preload design: the one preload that holds across every load a grasp must carry (/v1/design)."""

from __future__ import annotations

from typing import Literal

from fastapi import Query, Request, Response
from graspopt.solver.design.models import DesignResult
from graspopt.solver.model.spec import GraspSpec

from .. import work
from ..compute import compute_of
from ..requests import DesignRequest
from .shared import BARE, api_router, posted

router = api_router(prefix="/v1", tags=["grasp"])


@posted(router, "/design", DesignResult, "design", DesignRequest, GraspSpec)
async def design(
    request: Request,
    loads: str | None = Query(None, description=f"The loads as JSON text (required), {BARE}."),
    objective: Literal["max_margin", "min_preload"] | None = Query(None, description=f"max_margin (default), {BARE}."),
    margin: float | None = Query(None, description=f"The margin every contact keeps, for min_preload [N], {BARE}."),
) -> Response:
    """The one preload that makes a grasp hold across all the loads it must carry, and each
    load's answer with it (docs/design.md). The body is ``{"spec": …, "loads": …, …}`` or the bare
    spec with the options in the query."""
    return await compute_of(request).reply(request, work.design, loads=loads, objective=objective, margin=margin)
