"""Each contact's force and moment in its own frame (normal, two tangents): what a simulator's
contact or a force sensor on the finger reads (docs/results.md, contacts in their frames)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..linalg import Array
from .margins import ROUND_OFF

#: The frames a result's contact forces can also be given in.
FRAMES = ("world", "contact")


def add_contact_frames(contacts: list[dict[str, Any]], normals: Array, tangents: Array, length_scale: float) -> None:
    """Give each contact of a result its ``contact_frame``: the axes ``(n, o1, o2)`` (rows, world
    frame; the tangents by docs/method.md's rule) and its force and moment along them [N, N·m].

    Along the normal they are the contact's ``normal_force`` and ``normal_moment``, as the read-out
    gave them; a tangential component within round-off of the result's largest force (moments
    through the length scale ``L`` [m]) is 0, as the read-out's own fields are."""
    forces = np.array([c["force"] for c in contacts], dtype=float).reshape(-1, 3)
    moments = np.array([c["moment"] for c in contacts], dtype=float).reshape(-1, 3)
    cut = ROUND_OFF * max(
        float(np.abs(forces).max(initial=0.0)), float(np.abs(moments).max(initial=0.0)) / length_scale
    )
    for c, n, (o1, o2), f, m in zip(contacts, normals, tangents, forces, moments, strict=True):
        axes = np.array([n, o1, o2])
        force, moment = axes @ f, axes @ m
        force[0], moment[0] = c["normal_force"], c["normal_moment"]
        force[1:][np.abs(force[1:]) <= cut] = 0.0
        moment[1:][np.abs(moment[1:]) <= cut * length_scale] = 0.0
        c["contact_frame"] = {"axes": axes.tolist(), "force": force.tolist(), "moment": moment.tolist()}


def check_frame(frame: str) -> None:
    if frame not in FRAMES:
        raise ValueError(f"frame must be one of {', '.join(FRAMES)}, got {frame!r}")
