"""The loads a preload is designed for (docs/design.md, loads).

Either a list of wrenches (6-vectors ``(force [N], moment [N·m])`` or
``{"force", "moment"}``), or the object's weight seen from the hand in
several orientations::

    {"weight": W, "orientations": [R or q, ...]}     # W = m·g [N]
    {"weight": W, "sample": n, "seed": s}            # n uniformly random orientations

An orientation is the hand's (grasp frame's) rotation in the world, as a 3×3
matrix or a unit quaternion ``[w, x, y, z]`` (scalar first). The weight is
``(0, 0, −W)`` in the world, so ``R^T (0, 0, −W)`` in the grasp frame, acting
at the spec's reference point (no moment about it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from ..linalg import Array
from ..model.errors import SpecError
from ..model.jsontext import whole

#: More loads than this in one design are refused (each adds e variables and a copy of the constraints).
MAX_LOADS = 256
#: Largest seed of a sampled draw (scipy's random rotations take 32 bits).
MAX_SEED = 2**32 - 1


def _bad(field: str, message: str) -> SpecError:
    return SpecError([(field, message)])


def _finite(values: Any, n: int) -> bool:
    return (
        isinstance(values, list)
        and len(values) == n
        and all(isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in values)
        and all(abs(x) <= 1e9 for x in values)
    )


def _wrench(given: Any, field: str) -> Array:
    if isinstance(given, dict):
        if not set(given) <= {"force", "moment"}:
            raise _bad(field, 'give {"force": [fx, fy, fz], "moment": [mx, my, mz]} or a 6-vector')
        force, moment = given.get("force", [0.0, 0.0, 0.0]), given.get("moment", [0.0, 0.0, 0.0])
        if not (_finite(force, 3) and _finite(moment, 3)):
            raise _bad(field, "force and moment are three finite numbers each [N, N·m]")
        return np.array([*force, *moment], dtype=float)
    if not _finite(given, 6):
        raise _bad(field, "give six finite numbers (force [N], moment [N·m]) or {force, moment}")
    return np.array(given, dtype=float)


#: A quaternion this close to unit norm is one typed to six digits, and is normalised.
QUATERNION_SLACK = 1e-6


def _rotation(given: Any, field: str) -> Rotation:
    if _finite(given, 4):
        q = np.array(given, dtype=float)
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > QUATERNION_SLACK:  # digits enough to see how far: 1.0000032 shows, 1 did not
            raise _bad(field, f"a quaternion [w, x, y, z] must have norm 1 to {QUATERNION_SLACK:g}, got {norm:.10g}")
        return Rotation.from_quat(q / norm, scalar_first=True)
    if isinstance(given, list) and len(given) == 3 and all(_finite(r, 3) for r in given):
        R = np.array(given, dtype=float)
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
            raise _bad(field, "a rotation matrix must be orthonormal with determinant +1 (to 1e-6)")
        return Rotation.from_matrix(R)
    raise _bad(field, "give a 3×3 rotation matrix (rows) or a unit quaternion [w, x, y, z]")


def _weight(given: dict[str, Any]) -> tuple[Array, list[str]]:
    W = given["weight"]
    if isinstance(W, bool) or not isinstance(W, int | float) or not math.isfinite(W) or not 0 < W <= 1e9:
        raise _bad("loads.weight", "give the object's weight m·g as a positive number [N]")
    if "orientations" in given:
        if set(given) != {"weight", "orientations"}:
            raise _bad("loads", 'give {"weight": W, "orientations": [...]} or {"weight": W, "sample": n, "seed": s}')
        found = given["orientations"]
        if not isinstance(found, list) or not 1 <= len(found) <= MAX_LOADS:
            raise _bad("loads.orientations", f"give a list of 1 to {MAX_LOADS} orientations")
        rotations = Rotation.concatenate([_rotation(r, f"loads.orientations[{k}]") for k, r in enumerate(found)])
        names = [f"orientation {k}" for k in range(len(found))]
    else:
        if not set(given) <= {"weight", "sample", "seed"} or "sample" not in given:
            raise _bad("loads", 'give {"weight": W, "orientations": [...]} or {"weight": W, "sample": n, "seed": s}')
        n, seed = whole(given["sample"]), whole(given.get("seed", 0))
        if n is None or not 1 <= n <= MAX_LOADS:
            raise _bad("loads.sample", f"give a whole number from 1 to {MAX_LOADS}")
        if seed is None or not 0 <= seed <= MAX_SEED:  # scipy's draw takes 32 bits
            raise _bad("loads.seed", f"give a whole number from 0 to {MAX_SEED}")
        rotations = Rotation.random(n, random_state=seed)
        names = [f"sample {k}" for k in range(n)]
    forces = np.atleast_2d(rotations.inv().apply([0.0, 0.0, -float(W)]))  # the world's −z, in the grasp frame
    return np.hstack([forces, np.zeros((len(names), 3))]), names


def loads_of(given: Any) -> tuple[Array, list[str]]:
    """``(wrenches (K, 6), names)`` from the ``loads`` of a design request; SpecError names the field."""
    if isinstance(given, dict) and "weight" in given:
        return _weight(given)
    if not isinstance(given, list) or not 1 <= len(given) <= MAX_LOADS:
        raise _bad(
            "loads",
            f'give a list of 1 to {MAX_LOADS} wrenches, {{"weight": W, "orientations": [...]}} '
            'or {"weight": W, "sample": n, "seed": s}',
        )
    return np.array([_wrench(w, f"loads[{k}]") for k, w in enumerate(given)]), [f"load {k}" for k in range(len(given))]
