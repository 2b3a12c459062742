"""Where a cone program's answer is not unique: the multipliers that fit the same optimum, and
the directions the primal can move along without leaving it (docs/results.md, gradients).

At an optimum ``x`` with slacks ``s = b − A x`` and multipliers ``z`` (``P x + q + Aᵀz = 0``), the
limits that bind are those whose slack sits on its cone's boundary. Complementarity fixes where
each one's multiplier may point: a nonnegative row's is ``≥ 0``; a cone's on its boundary lies on
the ray opposite the slack; a cone at its vertex, anywhere in the cone. Another multiplier
``z + ζ`` fits the same optimum where ``Aᵀζ = 0`` within those directions; another primal
``x + d`` is optimal where every binding row keeps its slack (on a cone's boundary: on the slack's
ray) and, for a quadratic objective, ``P d = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..linalg import Array
from .cone import ConeProgram, ParametricProgram

#: A slack within this of its cone's boundary (relative to the largest slack, and 1) binds.
BOUND = 1e-6

#: A binding limit's multiplier below this (relative to the largest) is zero: a limit met exactly.
ZERO = 1e-6


#: Singular values below this (relative to the largest, on unit rows or columns) are zero.
RANK = 1e-9


@dataclass(frozen=True)
class Multipliers:
    """The optimum's multipliers, polished: ``z`` (rows,) solved from stationarity over the limits
    its slacks say bind, ``family`` (rows, k) an orthonormal basis of the ``ζ`` by which they can
    move and still fit (k = 0: unique), and ``weak`` the first binding row whose multiplier is zero
    (a limit met exactly: one-sided derivatives), or None."""

    z: Array
    family: Array
    weak: int | None


@dataclass(frozen=True)
class Binding:
    """Which limits bind, read from the slacks: nonnegative ``rows``; cones at their ``vertices``
    and on their ``boundaries`` (each ``(start, dim)``; a boundary's slack ray, unit, in ``rays``)."""

    rows: NDArray[np.intp]
    vertices: tuple[tuple[int, int], ...]
    boundaries: tuple[tuple[int, int], ...]
    rays: tuple[Array, ...]


def binding(program: ConeProgram, s: Array) -> Binding:
    """The limits of ``program`` whose slacks ``s`` are on their cones' boundaries (within ``BOUND``
    of the largest slack, and 1)."""
    tol = BOUND * max(1.0, float(np.abs(s).max(initial=0.0)))
    rows, vertices, boundaries, rays, start = [], [], [], [], 0
    for kind, dim in program.cones:
        block = s[start : start + dim]
        if kind == "nonneg":
            rows.append(start + np.flatnonzero(block <= tol))
        else:
            size = float(np.linalg.norm(block))
            if size <= tol:
                vertices.append((start, dim))
            elif block[0] - float(np.linalg.norm(block[1:])) <= tol:
                boundaries.append((start, dim))
                rays.append(block / size)
        start += dim
    found = np.concatenate(rows).astype(np.intp) if rows else np.zeros(0, dtype=np.intp)
    return Binding(found, tuple(vertices), tuple(boundaries), tuple(rays))


def polished(p: ParametricProgram, theta: Array, x: Array, b: Binding) -> Multipliers:
    """The multipliers of the optimum ``x`` of ``p`` at ``θ``, from its binding limits ``b``.

    An interior-point answer leaves every multiplier a little off its limit's: a limit met exactly
    with a zero multiplier shows one of some 1e-3 of the others at Clarabel's default accuracy.
    Which limits bind is read from the slacks (:func:`binding`); their multipliers then solve
    ``Aᵀz = −(P x + q)`` exactly, in the directions complementarity leaves them: a nonnegative
    row's ``≥ 0``, a boundary cone's on the ray opposite its slack, a vertex cone's anywhere."""
    program = p.program
    A, n_rows = program.A, program.A.shape[0]
    q = p.data_at(theta)[0]
    grad = q if program.P is None else program.P @ x + q
    B = _directions(b, n_rows)
    if not B.shape[1]:
        return Multipliers(np.zeros(n_rows), np.zeros((n_rows, 0)), None)
    M = A.T @ B
    alpha = np.linalg.lstsq(M, -grad, rcond=None)[0]  # the least-norm one where many fit
    top = max(float(np.abs(alpha).max()), 1e-300)
    k = len(b.rows)
    weak = [int(b.rows[j]) for j in range(k) if alpha[j] <= ZERO * top]
    at = k
    for start, dim in b.vertices:  # strictly inside the dual cone
        block = alpha[at : at + dim]
        if block[0] - float(np.linalg.norm(block[1:])) <= ZERO * top:
            weak.append(start)
        at += dim
    for j, (start, _) in enumerate(b.boundaries):
        if alpha[at + j] <= ZERO * top:
            weak.append(start)
    return Multipliers(B @ alpha, B @ _null(M), min(weak, default=None))


def _directions(b: Binding, n_rows: int) -> Array:
    """(rows, c): the unit directions the binding limits' multipliers may take, in the order
    nonnegative rows, vertex cones' rows, boundary cones' rays."""
    width = len(b.rows) + sum(d for _, d in b.vertices) + len(b.boundaries)
    B = np.zeros((n_rows, width))
    B[b.rows, np.arange(len(b.rows))] = 1.0
    at = len(b.rows)
    for start, dim in b.vertices:
        B[start : start + dim, at : at + dim] = np.eye(dim)
        at += dim
    for (start, dim), ray in zip(b.boundaries, b.rays, strict=True):
        B[start, at], B[start + 1 : start + dim, at] = 1.0, -ray[1:] / np.linalg.norm(ray[1:])
        B[start : start + dim, at] /= np.sqrt(2.0)
        at += 1
    return B


def optimal_face(p: ParametricProgram, b: Binding) -> Array:
    """(n, k): an orthonormal basis of the directions the primal can move along and stay optimal
    (every binding limit with a multiplier), in the variables the program is stated in
    (:func:`.cone.in_coordinates`'s)."""
    program = p.program
    A = program.A
    fixed = [A[b.rows]] + [A[start : start + dim] for start, dim in b.vertices]
    for (start, dim), ray in zip(b.boundaries, b.rays, strict=True):  # on the slack's ray
        rows = A[start : start + dim]
        fixed.append(rows - np.outer(ray, ray @ rows))
    if program.P is not None:
        fixed.append(program.P)
    F = np.vstack(fixed)
    return _null(F) if len(F) else np.eye(A.shape[1])


def _null(M: Array) -> Array:
    """(columns, k): an orthonormal basis of ``N(M)``, deciding on unit columns (a zero column is
    free)."""
    norms = np.linalg.norm(M, axis=0)
    free = norms == 0.0
    unit = M[:, ~free] / norms[~free] if free.any() else M / norms
    basis = np.zeros((M.shape[1], 0))
    if unit.shape[1]:
        _, sv, Vt = np.linalg.svd(unit, full_matrices=True)
        rank = int((sv > RANK * sv[0]).sum()) if len(sv) and sv[0] > 0 else 0
        if rank == M.shape[1]:  # no free column and full rank: the common case, unique multipliers
            return basis  # or optimum (two calls a differentiable solve), and nothing to orthonormalise
        inner = Vt[rank:].T / norms[~free][:, None]  # back from unit columns
        basis = np.zeros((M.shape[1], inner.shape[1]))
        basis[~free] = inner
    extra = np.eye(M.shape[1])[:, free]
    out = np.hstack([basis, extra])
    q, _ = np.linalg.qr(out) if out.shape[1] else (out, None)
    return q
