"""The load directions an evaluation asks about (docs/quality.md, directions).

A direction is a 6-vector ``(force [N], moment [N·m])``; a capacity ``λ*`` is
in units of it. Moment axes are scaled by the grasp's length scale ``L`` [m],
so that a unit of a moment axis (``L`` N·m) weighs like a unit of a force axis
(1 N) at the grasp's size.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..linalg import Array
from ..model.errors import SpecError
from ..model.jsontext import whole

#: More directions than this in one evaluation are refused (each is one solve).
MAX_DIRECTIONS = 1024

_NAMES = ("+fx", "-fx", "+fy", "-fy", "+fz", "-fz", "+mx", "-mx", "+my", "-my", "+mz", "-mz")


def axes(length_scale: float) -> tuple[Array, list[str]]:
    """The 12 ± axis wrenches, moments scaled by ``L`` [m], and their names (``+fx`` … ``-mz``)."""
    rows = np.zeros((12, 6))
    for k in range(6):
        scale = 1.0 if k < 3 else length_scale
        rows[2 * k, k], rows[2 * k + 1, k] = scale, -scale
    return rows, list(_NAMES)


def sample(n: int, seed: int, length_scale: float) -> Array:
    """``n`` directions uniform on the unit sphere of scaled wrenches (seeded: the same every run)."""
    u = np.random.default_rng(seed).standard_normal((n, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    u[:, 3:] *= length_scale
    return u


def _bad(message: str) -> SpecError:
    return SpecError([("directions", message)])


def _count(n: Any, what: str) -> int:
    k = whole(n)
    if k is None or not 1 <= k <= MAX_DIRECTIONS:
        raise _bad(f"{what} must be a whole number from 1 to {MAX_DIRECTIONS}, got {n!r}")
    return k


def directions_of(given: Any, length_scale: float) -> tuple[Array, list[str]]:
    """``(rows (k, 6), names)`` for ``"axes"``, ``{"sample": n, "seed": s}`` or a list of 6-vectors.

    Raises :class:`SpecError` naming ``directions`` for anything else.
    """
    if given is None or given == "axes":
        return axes(length_scale)
    if isinstance(given, dict):
        if not set(given) <= {"sample", "seed"} or "sample" not in given:
            raise _bad('give "axes", {"sample": n, "seed": s} or a list of 6-vectors [N, N·m]')
        n = _count(given["sample"], "sample")
        seed = whole(given.get("seed", 0))
        if seed is None or seed < 0:
            raise _bad(f"seed must be a whole number ≥ 0, got {given.get('seed')!r}")
        return sample(n, seed, length_scale), [f"sample {k}" for k in range(n)]
    if not isinstance(given, list) or not given:
        raise _bad('give "axes", {"sample": n, "seed": s} or a non-empty list of 6-vectors [N, N·m]')
    _count(len(given), "the number of directions")
    rows = []
    for k, row in enumerate(given):
        ok = isinstance(row, list) and len(row) == 6
        ok = ok and all(isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in row)
        if not ok or not all(abs(x) <= 1e9 for x in row):
            raise SpecError([(f"directions[{k}]", "give six finite numbers (force [N], moment [N·m])")])
        if not any(row):
            raise SpecError([(f"directions[{k}]", "a direction cannot be zero")])
        rows.append([float(x) for x in row])
    return np.array(rows), [f"direction {k}" for k in range(len(rows))]
