"""Load capacity along a direction (docs/quality.md, capacity).

For a base load ``w0`` and a direction ``d`` [N, N·m], the largest ``λ ≥ 0`` at
which ``w0 + λ d`` is held, every margin ``≥ m`` and every limit met, the
preload held::

    max λ   s.t.   t = t0 + λ t_d + E y   inside every cone, limits hold,   λ ≥ 0
                   t0 = −G_K^+ w0 + P s0,   t_d = −G_K^+ d

``t`` is affine in ``(y, λ)``, so this is one SOCP. The program is the solve's
parametric program (:func:`solver.optimisation.assembly.parametric_of`, over
``θ = (t0, y0, u_w)``) at ``θ = θ0 + λ θ_d``, ``θ_d = (t_d, 0, (G K G^T)^+ d)``: its
matrix is fixed but for the column of ``λ``, which is ``A_t t_d + A_u u_d``. One Clarabel solver is set up for a
grasp and only that column's values change between directions.

What stops ``λ``: at the optimum ``Σ_k z_k A_kλ = 1`` (stationarity in ``λ``, ``z``
the duals), so each limit's share of that sum says how much it holds ``λ``
back. Every limit whose share is within ``SHARE_TIE`` (relative) of the largest is named, in the
program's order: the contacts in input order, then the limits.
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass
from typing import Any

import clarabel
import numpy as np

from .. import cache
from ..kinematics.grasp import Grasp
from ..linalg import Array
from ..model.words import listed
from ..optimisation.assembly import fiber_rows_of, parametric_of
from ..optimisation.backends.clarabel_ import CONES, Csc, Data, answered, csc, settings, status_of
from ..optimisation.diagnosis import reached
from ..optimisation.least_motion import FiberRows
from ..optimisation.problem import GraspProblem, fiber_width, problem_of
from ..subspaces.decomposition import Decomposition

#: Shares of the dual sum within this of the largest (relative) are a tie, and each such limit is
#: named. Limits that bind together (two mirror contacts slipping at once) split the duals only as
#: evenly as the interior-point path is centred: 0.6 % apart was seen on the 4.1 gripper's c2 and
#: c3, and the other of the two came out larger on another machine or in reversed input order.
SHARE_TIE = 0.05


@dataclass(frozen=True)
class Capacity:
    """One direction's answer: ``status`` is ``optimal``, ``unbounded`` or what the solver said."""

    status: str
    capacity: float | None  # λ* [units of the direction]
    y: Array | None  # active coordinates at capacity
    limits: tuple[tuple[str, int, int], ...]  # the row labels that stop λ (see ConeProgram.row_labels)
    x: Array | None = None  # the solver's whole answer (y, z, λ), its slacks and its column of λ
    s: Array | None = None
    column: Array | None = None


@dataclass(frozen=True)
class CapacityProgram:
    """``b − A_t t0 − A_y0 y0 − A_u u0 − A_y y − λ (A_t t_d + A_u u_d) ∈ K`` and ``λ ≥ 0`` for one
    grasp, its limits and required margin; the base load (``t0``, and ``u0`` its object
    displacement) and current forces (``y0``) are data."""

    problem: GraspProblem  # margins ≥ m and the limits, stated parametric (for the sentences)
    A_y: Array  # (rows, e): e variables, y and the fiber's z where a displacement is bounded
    A_t: Array  # (rows, l): how t0 enters
    A_y0: Array  # (rows, e): how y0 enters
    A_u: Array  # (rows, 6): how the object's displacement under the load enters
    b: Array  # (rows,) at t0 = 0, y0 = 0
    cones: tuple[tuple[str, int], ...]
    labels: tuple[tuple[str, int, int], ...]
    fiber: FiberRows | None = None  # the z-QP's rows, when the program moves along the fiber

    def base(self, t0: Array, y0: Array, u0: Array) -> Array:
        """``b`` at the base load's part and preload ``t0`` [N, N·m], the current ``y0`` and the base
        load's object displacement ``u0`` [m, rad]."""
        return self.b - self.A_t @ t0 - self.A_y0 @ y0 - self.A_u @ u0

    def column(self, t_d: Array, u_d: Array) -> Array:
        """λ's column for a direction whose load part is ``t_d`` and object displacement ``u_d``."""
        return self.A_t @ t_d + self.A_u @ u_d


def capacity_program(g: Grasp, d: Decomposition, subspace: str) -> CapacityProgram:
    """The capacity program of a numeric grasp (its load and current forces are data)."""
    # min_change with the required margin: margins ≥ m, no margin variable (its objective is dropped)
    p = dataclasses.replace(problem_of(g, d, subspace, parametric=True), kind="min_change")
    full = parametric_of(g, d, subspace, ("min_change", p.margin))
    prog, r = full.program, fiber_width(g, d, subspace)
    rows = fiber_rows_of(full, r) if r else None
    l = d.matrices.G.shape[1]  # noqa: E741 - the paper's name
    return CapacityProgram(p, prog.A, *full.theta_blocks(l), prog.b, prog.cones, prog.row_labels, rows)


class CapacitySolver:
    """One set-up Clarabel solver for a :class:`CapacityProgram`: ``b`` changes per base load,
    λ's column per direction. Thread-safe: a call that finds it busy sets up its own."""

    def __init__(self, program: CapacityProgram):
        self.program = program
        rows, e = program.A_y.shape
        # λ ≥ 0 as one more row; λ's column is stored dense, so that every direction has its pattern
        Ay = csc(np.vstack([program.A_y, np.zeros((1, e))]))
        self._head = Ay.data
        self._indices = np.concatenate([Ay.indices, np.arange(rows + 1)])
        self._indptr = np.append(Ay.indptr, Ay.nnz + rows + 1)
        self._q = np.append(np.zeros(e), -1.0)  # maximise λ
        self._cones = [CONES[k](n) for k, n in program.cones] + [clarabel.NonnegativeConeT(1)]
        # the rows of one cone (one label) add up their shares of the dual sum
        labels = program.labels + (("lambda", -1, 0),)
        self._groups = list(dict.fromkeys(labels))
        index = {label: k for k, label in enumerate(self._groups)}
        self._group_of = np.array([index[label] for label in labels])
        self._lock = threading.Lock()
        self._solver: clarabel.DefaultSolver | None = None

    def solve(self, t0: Array, y0: Array, u0: Array, directions: list[tuple[Array, Array]]) -> list[Capacity]:
        """The capacity along each direction, given as its load part ``t_d = −G_K^+ d`` [N, N·m] and
        object displacement ``u_d = (G K G^T)^+ d`` [m, rad], on top of the base ``t0``, ``y0``, ``u0``."""
        b = np.append(self.program.base(t0, y0, u0), 0.0)
        if not self._lock.acquire(blocking=False):
            return CapacitySolver(self.program).solve(t0, y0, u0, directions)
        try:
            return [self._one(b, self.program.column(*dk), first=k == 0) for k, dk in enumerate(directions)]
        finally:
            self._lock.release()

    def _one(self, b: Array, direction: Array, first: bool) -> Capacity:
        column = np.append(direction, -1.0)
        data = np.concatenate([self._head, column])
        n = len(self._q)

        def problem() -> Data:
            A = Csc(data, self._indices, self._indptr, (len(b), n))
            return Csc.zeros(n, n), self._q, A, b, self._cones

        if self._solver is None:
            # set up on one fixed λ column (λ ≥ 0 alone), then updated like every later call: the
            # solver keeps the scaling of the data it was set up with, and a set-up solver's first
            # solve differs from its updated ones, so an answer must not depend on which direction
            # (of which earlier evaluation) came first
            fixed = np.concatenate([self._head, np.zeros(len(direction)), [-1.0]])
            A = Csc(fixed, self._indices, self._indptr, (len(b), n))
            self._solver = clarabel.DefaultSolver(Csc.zeros(n, n), self._q, A, b, self._cones, settings(True))
            first = True
        if first:
            self._solver.update(A=data, b=b)
        else:
            self._solver.update(A=data)
        sol = answered(self._solver.solve(), problem)
        status = status_of(sol)
        if status != "optimal":
            return Capacity(status, None, None, ())
        x = np.asarray(sol.x)
        shares = np.bincount(self._group_of, weights=np.asarray(sol.z) * column, minlength=len(self._groups))
        tied = np.flatnonzero(shares >= shares.max() * (1.0 - SHARE_TIE)) if shares.max() > 0.0 else np.zeros(0, int)
        limits = tuple(self._groups[k] for k in tied.tolist() if self._groups[k][0] != "lambda")
        return Capacity(status, max(float(x[-1]), 0.0), x[:-1], limits, x, np.asarray(sol.s), column)


def compiled_capacity(g: Grasp, d: Decomposition, subspace: str) -> CapacitySolver:
    """The capacity solver of a numeric grasp, reused while its geometry, limits and objective
    repeat (its keys: every field of its spec but a call's)."""
    key = cache.digest("capacity", subspace, g.geometry, g.program)
    return cache.shared.get(key, lambda: CapacitySolver(capacity_program(g, d, subspace)), _size)


def _size(c: CapacitySolver) -> int:
    """Its arrays, and as much again for the set-up Clarabel solver."""
    return 2 * cache.nbytes(c.program)


def reports(program: CapacityProgram, limits: tuple[tuple[str, int, int], ...]) -> list[dict[str, Any]]:
    """The report of each limit that stops a direction (see :func:`solver.optimisation.diagnosis.reached`),
    once each: a frictionless contact's margin and its ``f_n ≥ 0`` are one limit, ``would pull``."""
    entries: dict[str, dict[str, Any]] = {}
    for label in limits:
        entry = reached(program.problem, label)
        entries.setdefault(entry["message"], entry)
    return list(entries.values())


def sentence(entries: list[dict[str, Any]]) -> str | None:
    """What stops a direction in one sentence: ``contacts c2 and c3 slip`` where every limit is a
    contact that slips (or would pull), else the limits' own sentences joined by ``and``."""
    if not entries:
        return None
    if len(entries) > 1:
        for verb, plural in ((" slips", " slip"), (" would pull", " would pull")):
            said = [e["message"] for e in entries]
            if all(
                e.get("contact") and m == f"contact {e['contact']}{verb}" for e, m in zip(entries, said, strict=True)
            ):
                return f"contacts {listed([e['contact'] for e in entries])}{plural}"
    return listed([e["message"] for e in entries])
