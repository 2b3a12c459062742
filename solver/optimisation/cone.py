"""A grasp's conic program in Clarabel's standard form, and its parametric form.

    minimise ½ xᵀ P x + qᵀ x   subject to   b − A x ∈ K

with ``K`` a product of nonnegative orthants and second-order cones (each
friction cone is one ``SOC(1 + k)``). Variables ``x = (y, s)`` where ``s`` is the
worst margin when it is maximised; the limits-violation program of the
infeasibility diagnosis has ``x = (y, v)`` with one slack ``v ≥ 0`` per limit.
Every row is labelled with the limit it states.

Writing the rows (solver/optimisation/assembly.py) is separate from solving them: any backend
that takes this form can solve it, and tests can inspect it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from ..linalg import Array


@dataclass(frozen=True)
class ConeProgram:
    """``min ½ xᵀPx + qᵀx  s.t.  b − A x ∈ K``; ``cones`` lists ``("nonneg"|"soc", dim)``.

    ``P`` is dense symmetric (or None for a linear objective); ``offset`` is the
    objective's constant, so that ``objective = ½ xᵀPx + qᵀx + offset``; a
    solution reports its first ``n_y`` variables (``y``; all, for the violation
    program); ``margin_index`` is the variable ``s`` when the margin is maximised.
    ``row_labels`` say what each row limits, ``(kind, contact or box index, row)`` with ``kind``
    one of solver/kernels/records.py's ``ROW_KINDS``; ``slack_labels`` the same of each slack
    variable of the violation program.
    """

    P: Array | None
    q: Array
    A: Array
    b: Array
    cones: tuple[tuple[str, int], ...]
    n_y: int
    offset: float = 0.0
    margin_index: int | None = None
    slack_labels: tuple[tuple[str, int, int], ...] = field(default=())
    row_labels: tuple[tuple[str, int, int], ...] = field(default=())

    @property
    def is_linear(self) -> bool:
        """True when every cone is a nonnegative orthant (an LP or QP)."""
        return all(kind == "nonneg" for kind, _ in self.cones)


@dataclass(frozen=True)
class ParametricProgram:
    """A cone program over ``x = (y, s)`` whose data are affine in the parameters
    ``θ = (t0, y0, u_w)``: the load/preload part ``t0`` (l,), the current active
    coordinates ``y0`` (e,) and the object's displacement under the load change ``u_w`` (6,)::

        b = b0 − A_θ θ,   q = q0 + P_θ θ,   offset = offset0 + ½ θᵀ P_θθ θ + q_θ θ

    Built once per geometry, limits and objective; only ``b`` and ``q`` change between calls,
    which is what a persistent solver can update.
    """

    program: ConeProgram  # at θ = 0
    A_t: Array
    P_t: Array
    q_t: Array
    P_tt: Array
    coordinates: Array | None = None  # stated over x' = T x: the first variables are T^{-1} x' (see in_coordinates)

    def data(self, t0: Array, y0: Array, u_w: Array) -> tuple[Array, Array, float]:
        """``(q, b, offset)`` for given ``t0``, ``y0`` and ``u_w``."""
        return self.data_at(np.concatenate([t0, y0, u_w]))

    def data_at(self, theta: Array) -> tuple[Array, Array, float]:
        """``(q, b, offset)`` at ``θ = (t0, y0, u_w)`` given as one vector."""
        prog = self.program
        q, offset = prog.q, prog.offset
        if self._moves_objective:  # a linear objective (max_margin) has no θ terms
            q = q + self.P_t @ theta
            offset = offset + float(0.5 * theta @ self.P_tt @ theta + self.q_t @ theta)
        return q, prog.b - self.A_t @ theta, float(offset)

    def theta_blocks(self, l: int) -> tuple[Array, Array, Array]:
        """``A_θ`` split as the columns of ``t0`` (its first ``l``), ``y0`` and ``u_w`` (the last 6)."""
        return self.A_t[:, :l], self.A_t[:, l:-6], self.A_t[:, -6:]

    def at(self, t0: Array, y0: Array, u_w: Array) -> ConeProgram:
        """The program at ``θ = (t0, y0, u_w)`` (over the stated coordinates)."""
        q, b, offset = self.data(t0, y0, u_w)
        return replace(self.program, q=q, b=b, offset=offset)

    @functools.cached_property
    def cone_row_spaces(self) -> tuple[Array, ...]:
        """Per cone, an orthonormal basis of its rows of ``A`` (singular values above 1e-9 of the
        largest): what binds when the cone's slack is at its vertex. Fixed per program, made once."""
        out, start = [], 0
        for _, dim in self.program.cones:
            out.append(_row_space(self.program.A[start : start + dim]))
            start += dim
        return tuple(out)

    @functools.cached_property
    def _moves_objective(self) -> bool:
        """Whether θ enters the objective (``q`` or its constant)."""
        return bool(self.P_t.any() or self.P_tt.any() or self.q_t.any())


def _row_space(M: Array) -> Array:
    if not np.abs(M).max(initial=0.0):
        return np.zeros((0, M.shape[1]))
    _, sv, Vt = np.linalg.svd(M, full_matrices=False)
    return Vt[sv > 1e-9 * sv[0]]


def in_coordinates(p: ParametricProgram, T: Array) -> ParametricProgram:
    """The same program over ``x' = T x`` for its first ``k`` variables (``T`` (k, k) invertible;
    the rest, the margin, as they are), with ``T^{-1}`` kept to read ``x`` back. Entries of the
    new matrix within 1e-15 of their row's largest are round-off of exact zeros (a row that is
    ``T``'s own becomes a unit row) and are dropped, so that its sparsity is the new form's."""
    k, prog = T.shape[0], p.program
    back = np.eye(len(prog.q))
    back[:k, :k] = np.linalg.inv(T)
    A = prog.A @ back
    A[np.abs(A) <= 1e-15 * np.abs(A).max(axis=1, initial=0.0)[:, None]] = 0.0
    P = None if prog.P is None else back.T @ prog.P @ back
    program = replace(prog, A=A, q=back.T @ prog.q, P=None if P is None else 0.5 * (P + P.T))
    return ParametricProgram(program, p.A_t, back.T @ p.P_t, p.q_t, p.P_tt, back[:k, :k])
