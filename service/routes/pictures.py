"""Pictures of a grasp: the viewer's scene (/v1/scene) and a drawing of the solved grasp (/v1/plot)."""

from __future__ import annotations

from typing import Literal

from fastapi import Query, Request, Response
from graspopt.solver.model.result import Scene
from graspopt.solver.model.spec import GraspSpec

from .. import work
from ..compute import compute_of
from .shared import ERRORS, api_router, posted, request_body

router = api_router(prefix="/v1", tags=["grasp"])


@posted(router, "/scene", Scene, "scene", GraspSpec)
async def scene(request: Request) -> Response:
    """The grasp's geometry as drawn: contacts with unit normals, joints and limbs (for a URDF, from
    the robot's kinematics at its configuration), in the frame of the spec's positions [m]."""
    return await compute_of(request).reply(request, work.scene, inline=True)


_IMAGES = {
    "image/svg+xml": {"schema": {"type": "string"}},
    "image/png": {"schema": {"type": "string", "format": "binary"}},
}


@router.post(
    "/plot",
    operation_id="plot",
    response_class=Response,
    responses={200: {"content": _IMAGES, "description": "The picture."}, **ERRORS},
    openapi_extra=request_body(GraspSpec),
)
async def plot(
    request: Request,
    format: Literal["svg", "png"] = "svg",
    parts: bool = Query(False, description="Also draw each force's load / active / preload parts."),
) -> Response:
    """A picture of the solved grasp: contacts, friction cones, limbs, and each contact's force on
    the object to a stated scale (geometry and URDF forms)."""
    return await compute_of(request).reply(request, work.plot, fmt=format, parts=parts)
