"""Is a well-formed spec physically plausible? The ``checks`` of every solve (docs/results.md, checks).

A spec can pass every field's validation and still describe no real grasp: one normal typed
with the wrong sign, or positions typed in millimetres. The answer to such a spec is still
computed (it is what the model says), but a careful engineer wants to be told before the
joints move: each check is a field and a sentence, and the result's message and table put
them first.

The checks read what they need of the spec once, with its numbers (:func:`checks_of`, called
by :func:`.grasp.grasp_of`), and run when the grasp's matrices are made (the length scale is
theirs).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..kernels import gjk
from ..linalg import Array
from ..model.schema import Robot
from ..model.spec import GraspSpec
from .link_geometry import placements
from .matrices import GraspMatrices
from .urdf import Kinematics

#: A length scale beyond this [m] is no hand's or robot's: the positions are likely in mm.
MAX_LENGTH_SCALE = 5.0

#: A URDF-form contact this far [m] from its link's collision geometry is likely on another link
#: (a contact on a pad lies within millimetres of it).
OFF_GEOMETRY = 0.01
#: ... and this far from its link's frame, where the link has no primitive geometry to judge by.
OFF_FRAME = 0.1

#: A normal whose cosine with the direction to the object's inside is below this, seen from both
#: estimates of that inside, points away from the object (a little past perpendicular: a palm
#: contact far to the side of the reference point is still a contact).
AWAY = -0.1


@dataclass(frozen=True)
class Read:
    """What the checks read of a spec: the contacts' names, positions (k, 3) [m] (None where not
    every contact has one) and normals (k, 3), the reference point [m], the URDF form's contacts on
    links ``(index, name, link, position)`` with its robot and kinematics, and the field a wrong
    length scale is blamed on."""

    names: tuple[str, ...]
    positions: Array | None
    normals: Array
    reference: Array
    on_links: tuple[tuple[int, str, str, Array], ...]
    robot: Robot | None
    kinematics: Kinematics | None
    lengths: str


def checks_of(spec: GraspSpec) -> Callable[[GraspMatrices], list[dict[str, Any]]]:
    """The checks of a validated, resolved spec, as a function of its matrices (:func:`checks`)."""
    contacts = spec.contacts
    placed = all(c.position is not None for c in contacts)
    read = Read(
        tuple(c.name for c in contacts),
        np.array([c.position for c in contacts], dtype=float) if placed else None,
        np.array([c.normal for c in contacts], dtype=float),
        np.asarray(spec.reference_point, dtype=float),
        tuple(
            (i, c.name, c.link, np.asarray(c.position))
            for i, c in enumerate(contacts)
            if c.link is not None and c.position is not None
        ),  # fmt: skip
        spec.robot,
        spec._kinematics,
        "matrices.G" if spec.matrices is not None else "contacts[].position",
    )
    return functools.partial(checks, read)


def checks(read: Read, m: GraspMatrices) -> list[dict[str, Any]]:
    """The checks of a spec as read and its matrices, in field order: the contacts' normals
    (where positions are given), then the units."""
    out = _normals(read) if read.positions is not None else []
    if read.robot is not None:
        out += _links(read)
    L = m.length_scale
    if L > MAX_LENGTH_SCALE:
        out.append(
            {
                "field": read.lengths,
                "message": f"the grasp's length scale is {L:.3g} m, far beyond a hand's or a robot's: are the "
                f"positions in mm? Lengths are in metres, and the linear model's translation threshold "
                f"(0.1 × length scale = {0.1 * L:.3g} m) and the moments' scale follow from them",
            }
        )
    return out


def _normals(read: Read) -> list[dict[str, Any]]:
    """A contact whose normal points away from the object, judged from the reference point and
    from the contacts' centroid (both must say so: either alone can sit beside the contact). The
    arithmetic is compiled (``gjk.facing_away``): a new geometry pays it once, and in numpy the
    same dozen products cost as much as the grasp's matrices."""
    assert read.positions is not None
    away = gjk.facing_away(read.positions, read.normals, read.reference, AWAY)
    return [
        {
            "field": f"contacts[{i}].normal",
            "message": f"contact {read.names[i]}'s normal points away from the object (seen from the "
            "reference point and the contacts' centroid): normals point into the object; is its sign flipped?",
        }
        for i in away
    ]


def _links(read: Read) -> list[dict[str, Any]]:
    """A URDF-form contact far from the link it names, with the link it is nearest."""
    on = read.on_links
    found = placements(read.kinematics, read.robot, [(link, position) for _, _, link, position in on])  # type: ignore[arg-type]
    out = []
    for (i, name, link, _), p in zip(on, found, strict=True):
        if p.distance <= (OFF_GEOMETRY if p.to == "geometry" else OFF_FRAME):
            continue
        what = "collision geometry" if p.to == "geometry" else "frame (it has no primitive collision geometry)"
        said = f"contact {name} is {100 * p.distance:.3g} cm from link {link}'s {what}"
        if p.nearest is not None and p.nearest_distance is not None and p.nearest_distance < p.distance:
            said += f"; it is {1000 * p.nearest_distance:.3g} mm from {p.nearest}'s: is it on {p.nearest}?"
        else:
            said += ": is its position or its link mistyped?"
        out.append({"field": f"contacts[{i}].link", "message": said})
    return out
