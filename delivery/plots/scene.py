"""What a picture of a grasp shows besides its forces: contact points, joints and the limbs
between them, in the frame of the spec's positions, for the geometry and URDF forms alike."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from graspopt.solver.kinematics import urdf
from graspopt.solver.kinematics.resolve import kinematics_of
from graspopt.solver.linalg import Array
from graspopt.solver.model.errors import SpecError
from graspopt.solver.model.spec import GraspSpec


@dataclass(frozen=True)
class DrawnJoint:
    name: str
    origin: Array  # (3,) [m]
    prismatic: bool


@dataclass(frozen=True)
class DrawnScene:
    positions: Array  # (n_contacts, 3) [m]
    joints: tuple[DrawnJoint, ...]
    limbs: tuple[tuple[Array, Array], ...]  # segments [m]: joint to joint, joint to the contacts on its link
    extent: float  # [m]: the largest distance between any two of the points above (at least 1 mm)


def _geometry(spec: GraspSpec) -> tuple[list[DrawnJoint], list[tuple[Array, Array]]]:
    joints = [DrawnJoint(j.name, np.asarray(j.origin, dtype=float), j.type == "prismatic") for j in spec.joints]
    at = {j.name: j.origin for j in joints}
    limbs = [(at[j.parent], at[j.name]) for j in spec.joints if j.parent is not None]
    limbs += [(at[c.link], np.asarray(c.position, dtype=float)) for c in spec.contacts if c.link in at]
    return joints, limbs


def _urdf(spec: GraspSpec) -> tuple[list[DrawnJoint], list[tuple[Array, Array]]]:
    kin = kinematics_of(spec)
    names, origins, parents = urdf.joint_positions(spec, kin)
    prismatic = dict(zip(kin.joint_names, kin.prismatic.tolist(), strict=True))
    joints = [DrawnJoint(n, o, bool(prismatic.get(n, False))) for n, o in zip(names, origins, strict=True)]
    limbs = [(origins[p], origins[k]) for k, p in enumerate(parents) if p >= 0]
    for c in spec.contacts:
        if c.link is not None and c.position is not None:
            fid = urdf.link_frame(kin.model, c.link, "contacts.link")
            k = int(kin.model.frames[fid].parentJoint) - 1
            if k >= 0:
                limbs.append((origins[k], np.asarray(c.position, dtype=float)))
    return joints, limbs


def drawable(spec: GraspSpec) -> None:
    """Refuse a spec with nothing to draw: the matrix form without its contacts' positions."""
    if spec.matrices is not None and any(c.position is None for c in spec.contacts):
        raise SpecError(
            [("matrices", "a picture of the matrix form needs every contact's position (the joints are not drawn)")]
        )


def scene_of(spec: GraspSpec) -> DrawnScene:
    """The scene of a validated spec: contacts, joints and limbs in the geometry and URDF forms, the
    contacts alone in the matrix form (which has no joint positions; :func:`drawable` first)."""
    drawable(spec)
    positions = np.array([c.position for c in spec.contacts], dtype=float).reshape(-1, 3)
    joints: list[DrawnJoint] = []
    limbs: list[tuple[Array, Array]] = []
    if spec.matrices is None:
        joints, limbs = _urdf(spec) if spec.robot is not None else _geometry(spec)
    points = np.vstack(
        [positions, np.asarray(spec.reference_point, dtype=float)[None]] + [j.origin[None] for j in joints]
    )
    gaps = points[:, None, :] - points[None, :, :]
    extent = max(float(np.sqrt((gaps * gaps).sum(axis=2)).max()), 1e-3)
    return DrawnScene(positions, tuple(joints), tuple(limbs), extent)


def scene_json(spec: GraspSpec) -> dict[str, Any]:
    """The scene as JSON (docs/pictures.md, the viewer): contacts with unit normals, joints, limbs [m]."""
    sc = scene_of(spec)
    normals = [c.normal for c in spec.contacts]  # unit, in the base frame (validation normalised them)
    contacts = [
        {"name": c.name, "model": c.model, "friction": c.friction, "position": p.tolist(), "normal": list(n)}
        for c, p, n in zip(spec.contacts, sc.positions, normals, strict=True)
    ]
    return {
        "contacts": contacts,
        "joints": [{"name": j.name, "origin": j.origin.tolist(), "prismatic": j.prismatic} for j in sc.joints],
        "limbs": [[a.tolist(), b.tolist()] for a, b in sc.limbs],
        "reference_point": list(spec.reference_point),
        "extent": sc.extent,
    }
