"""How far a URDF-form contact lies from the link it names: the plausibility check of its placement.

A contact typed on the wrong link (the index contact on the ring fingertip) gives a spec that
validates and solves, with forces the hand cannot make. Its position says where it touches; its
link's collision geometry (the URDF's boxes, spheres, cylinders and capsules, placed by
pinocchio) says where that link is. A contact far from its own link's geometry, and near
another's, is named with the link it is near.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..linalg import Array
from ..model.schema import Robot
from .urdf import Kinematics, _base_placement, _pinocchio


@dataclass(frozen=True)
class Placement:
    """Where one contact point is from the links: its own link's distance [m] and what it was
    measured to (``geometry`` or ``frame``: its body has no primitive collision geometry), and the
    nearest link of another body by geometry, with its distance (None: none has any)."""

    distance: float
    to: str
    nearest: str | None
    nearest_distance: float | None


@functools.lru_cache(maxsize=32)
def _collision(model: Any, text: str) -> Any:
    """The URDF's collision geometry (None where pinocchio cannot build it: a mesh it cannot find)."""
    pin = _pinocchio()
    try:
        return pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
    except Exception:  # noqa: BLE001 - no geometry is no check, never a refusal
        return None


def _distance(shape: Any, p: Array) -> float | None:
    """Distance [m] from ``p`` (in the shape's frame) to a primitive shape; 0 inside; None: not a primitive."""
    kind = type(shape).__name__
    if kind == "Box":
        return float(np.linalg.norm(np.maximum(np.abs(p) - np.asarray(shape.halfSide), 0.0)))
    if kind == "Sphere":
        return max(float(np.linalg.norm(p)) - shape.radius, 0.0)
    if kind in ("Cylinder", "Capsule"):
        radial, along = float(np.hypot(p[0], p[1])), abs(float(p[2]))
        if kind == "Capsule":
            return max(float(np.hypot(radial, max(along - shape.halfLength, 0.0))) - shape.radius, 0.0)
        return float(np.hypot(max(radial - shape.radius, 0.0), max(along - shape.halfLength, 0.0)))
    return None


def placements(kin: Kinematics, robot: Robot, contacts: list[tuple[str, Array]]) -> list[Placement]:
    """For each ``(link, position)`` (position in the frame of the spec's positions [m]), how far it
    is from its link's body: the geometry of every link that moves with it (a fingertip link fixed
    to the distal phalanx is the same body)."""
    pin = _pinocchio()
    model, geom = kin.model, _collision(kin.model, kin.text)
    data = model.createData()
    pin.framesForwardKinematics(model, data, kin.q)
    base = _base_placement(robot, model, data)
    shapes: list[tuple[int, str, Any, Any]] = []  # (body's joint, link, shape, its placement in the world)
    if geom is not None:
        for g in geom.geometryObjects:
            frame = model.frames[g.parentFrame]
            shapes.append((frame.parentJoint, frame.name, g.geometry, data.oMf[g.parentFrame] * g.placement))
    out = []
    for link, position in contacts:
        world = base.act(np.asarray(position, dtype=float))
        fid = model.getFrameId(link, pin.FrameType.BODY)
        body = model.frames[fid].parentJoint
        own, nearest, closest = np.inf, None, np.inf
        for joint, name, shape, placed in shapes:  # in the URDF's order: the first of a tie
            d = _distance(shape, placed.actInv(world))
            if d is None:
                continue
            if joint == body:
                own = min(own, d)
            elif d < closest:
                nearest, closest = name, d
        if np.isfinite(own):
            out.append(Placement(own, "geometry", nearest, closest if nearest else None))
        else:
            frame = float(np.linalg.norm(world - data.oMf[fid].translation))
            out.append(Placement(frame, "frame", nearest, closest if nearest else None))
    return out
