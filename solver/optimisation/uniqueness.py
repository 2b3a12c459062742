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

from ..linalg import Array
from .cone import ParametricProgram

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


def polished(p: ParametricProgram, theta: Array, x: Array, s: Array) -> Multipliers:
    """The multipliers of the optimum ``x`` (slacks ``s``) of ``p`` at ``θ``, from its binding rows.

    An interior-point answer leaves every multiplier a little off its limit's: a limit met exactly
    with a zero multiplier shows one of some 1e-3 of the others at Clarabel's default accuracy.
    Which limits bind is read from the slacks (within 1e-6 of their scale); their multipliers then
    solve ``Aᵀz = −(P x + q)`` exactly, in the directions complementarity leaves them."""
    program = p.program
    q = p.data_at(theta)[0]
    grad = q if program.P is None else program.P @ x + q
    scale = max(1.0, float(np.abs(s).max(initial=0.0)))
    columns: list[Array] = []
    signed: list[int] = []
    vertices: list[tuple[int, int]] = []
    start = 0  # the directions, which are ≥ 0, the vertex blocks
    for kind, dim in program.cones:
        block = s[start : start + dim]
        if kind == "nonneg":
            for i in np.flatnonzero(block <= BOUND * scale):
                signed.append(len(columns))
                columns.append(_unit(len(s), start + int(i)))
        elif np.linalg.norm(block) <= BOUND * scale:  # at its vertex: every direction of the cone
            vertices.append((len(columns), dim))
            columns += [_unit(len(s), start + i) for i in range(dim)]
        elif block[0] - np.linalg.norm(block[1:]) <= BOUND * scale:  # on its boundary: z ⊥ s, on the ray
            ray = np.zeros(len(s))
            ray[start], ray[start + 1 : start + dim] = 1.0, -block[1:] / np.linalg.norm(block[1:])
            signed.append(len(columns))
            columns.append(ray / np.sqrt(2.0))
        start += dim
    if not columns:
        return Multipliers(np.zeros(len(s)), np.zeros((len(s), 0)), None)
    B = np.column_stack(columns)
    alpha = np.linalg.lstsq(program.A.T @ B, -grad, rcond=None)[0]
    top = max(float(np.abs(alpha).max()), 1e-300)
    weak = [j for j in signed if alpha[j] <= ZERO * top]
    for j, dim in vertices:  # strictly inside the dual cone
        block = np.asarray(alpha[j : j + dim], dtype=float)
        if block[0] - np.linalg.norm(block[1:]) <= ZERO * top:
            weak.append(j)
    first = min((int(np.flatnonzero(B[:, j])[0]) for j in weak), default=None)
    return Multipliers(B @ alpha, B @ _null(program.A.T @ B), first)


def optimal_face(p: ParametricProgram, s: Array) -> Array:
    """(n, k): an orthonormal basis of the directions the primal can move along and stay optimal
    (its binding rows read from the slacks ``s``, as :func:`polished` reads them, each with a
    multiplier), in the variables the program is stated in (:func:`.cone.in_coordinates`'s)."""
    program = p.program
    A, fixed, start = program.A, [], 0
    scale = max(1.0, float(np.abs(s).max(initial=0.0)))
    for kind, dim in program.cones:
        block, rows = s[start : start + dim], A[start : start + dim]
        if kind == "nonneg":
            fixed.append(rows[block <= BOUND * scale])
        elif np.linalg.norm(block) <= BOUND * scale:  # at its vertex
            fixed.append(rows)
        elif block[0] - np.linalg.norm(block[1:]) <= BOUND * scale:  # on its boundary: on the slack's ray
            ray = block / np.linalg.norm(block)
            fixed.append(rows - np.outer(ray, ray @ rows))
        start += dim
    if program.P is not None:
        fixed.append(program.P)
    F = np.vstack(fixed) if fixed else np.zeros((0, A.shape[1]))
    return _null(F) if len(F) else np.eye(A.shape[1])


def _unit(n: int, i: int) -> Array:
    out = np.zeros(n)
    out[i] = 1.0
    return out


def _null(M: Array) -> Array:
    """(columns, k): an orthonormal basis of ``N(M)``, deciding on unit columns (a zero column is
    free)."""
    norms = np.linalg.norm(M, axis=0)
    free = norms == 0.0
    unit = M[:, ~free] / norms[~free]
    basis = np.zeros((M.shape[1], 0))
    if unit.shape[1]:
        _, sv, Vt = np.linalg.svd(unit, full_matrices=True)
        rank = int((sv > RANK * sv[0]).sum()) if len(sv) and sv[0] > 0 else 0
        inner = Vt[rank:].T / norms[~free][:, None]  # back from unit columns
        basis = np.zeros((M.shape[1], inner.shape[1]))
        basis[~free] = inner
    extra = np.eye(M.shape[1])[:, free]
    out = np.hstack([basis, extra])
    q, _ = np.linalg.qr(out) if out.shape[1] else (out, None)
    return q
