"""Clarabel called directly on the assembled cone program (the fast path).

Two entry points: :func:`solve` (the backend signature: assemble, set up, solve)
and :class:`PersistentSolver`, which keeps one set-up Clarabel solver per
parametric program and only updates ``q`` and ``b`` between calls.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import clarabel
import daqp
import numpy as np
from scipy import sparse

from ...kernels import parametric as kernel
from ...linalg import Array
from ..cone import ConeProgram, ParametricProgram
from ..problem import GraspProblem
from . import Solution

STATUS = {
    "Solved": "optimal",
    "ActiveSetSolved": "optimal",  # answered by active_set, after Clarabel and its retries did not
    "AlmostSolved": "optimal",
    "PrimalInfeasible": "infeasible",
    "AlmostPrimalInfeasible": "infeasible",
    "DualInfeasible": "unbounded",
    "AlmostDualInfeasible": "unbounded",
}

CONES = {"nonneg": clarabel.NonnegativeConeT, "soc": clarabel.SecondOrderConeT}


def settings(
    persistent: bool, equilibrate: bool = True, regularisation: float | None = None
) -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.presolve_enable = not persistent  # data updates need the problem as given
    s.input_sparse_dropzeros = False
    s.equilibrate_enable = equilibrate
    if regularisation is not None:
        s.static_regularization_constant = regularisation
    return s


#: The settings a solve without an answer is tried again with, in turn (see :func:`answered`).
RETRIES = (
    {"equilibrate": False},
    {"equilibrate": False, "regularisation": 1e-7},
    {"regularisation": 1e-6},
    {"equilibrate": False, "regularisation": 1e-6},
)


def status_of(sol: object) -> str:
    """Our status of a Clarabel solution (``solver_error`` for every status without an answer)."""
    return STATUS.get(str(sol.status).split(".")[-1], "solver_error")  # type: ignore[attr-defined]


@dataclass(frozen=True, slots=True)
class Csc:
    """A compressed-sparse-column matrix as Clarabel's Python binding reads one: its ``data``,
    ``indices``, ``indptr`` and ``shape`` attributes, and ``has_canonical_format`` (columns' rows
    sorted, no duplicates), the attributes of a scipy CSC matrix (its binding's
    ``cscmatrix_py.rs`` reads those and no others; ``nnz`` is kept for older versions).

    Why not scipy's: its constructor checks the arrays' format and chooses their index type, work
    already done for arrays built right here, and a large share of a new geometry's first solve
    (:func:`clarabel_data` pays it every time).
    """

    data: Array  # (nnz,)
    indices: np.ndarray  # (nnz,) row of each entry, ascending within a column
    indptr: np.ndarray  # (columns + 1,) where each column's entries start
    shape: tuple[int, int]
    has_canonical_format: bool = True

    @property
    def nnz(self) -> int:
        return len(self.data)

    @staticmethod
    def zeros(rows: int, cols: int) -> Csc:
        return Csc(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(cols + 1, dtype=np.int64), (rows, cols))


#: A Clarabel problem's data: ``(P, q, A, b, cones)``, P (upper triangle) and A in CSC.
Data = tuple[Csc | sparse.csc_matrix, Array, Csc | sparse.csc_matrix, Array, list[Any]]


def _confirmed_unbounded(sol: Any, data: Data) -> Any:
    """An unbounded verdict solved again without equilibration: an optimum found then is kept,
    since its dual point bounds the objective and so refutes the verdict.

    Seen: a max_margin over (y, z) in the coordinates that make the displacement bounds boxes
    (a soft parallel jaw, torque and displacement bounded: entries of 266 beside ones of 1), where
    Clarabel with equilibration declared DualInfeasible after one iteration, and without it
    solved in 7 to the optimum the original coordinates and cvxpy give (margin 2.7095 N)."""
    again = clarabel.DefaultSolver(*data, settings(False, equilibrate=False)).solve()
    return again if status_of(again) == "optimal" else sol


def answered(sol: Any, data: Callable[[], Data]) -> Any:
    """Clarabel's ``sol``; when it ended without an answer (out of iterations, numerical trouble),
    the same problem (``data()``, built only then) solved again with each of :data:`RETRIES` in
    turn, the first answer kept; an unbounded verdict confirmed (:func:`_confirmed_unbounded`).
    Every Clarabel solve of the package goes through here.

    Seen: ``min ‖y‖²`` under bounds that ``y = 0`` meets strictly (every contact bonded, no load)
    ran out of iterations with equilibration and solved in 7 without; a capacity direction the
    grasp holds without end read "did not solve" instead of unbounded. A min_effort program over
    every internal force of two bonded contacts at one point (a matrix entry of 6e-18 beside ones
    of 0.8) stalled (InsufficientProgress) both ways, and solved with the static regularisation
    at 1e-7 instead of 1e-8. A min_effort program over every internal force of a random grasp
    whose best margin is 0 (two flipped frictionless normals) stalled with every setting but a
    regularisation of 1e-6 with equilibration; another such grasp only with 1e-6 without it.
    Those programs have no interior (their best margin is 0), which an interior-point method
    meets only by luck of its settings: a program of nonnegative cones alone (a QP) that every
    retry leaves unanswered goes to an active-set method, :func:`active_set`, which needs none.
    """
    status = status_of(sol)
    if status == "unbounded":
        return _confirmed_unbounded(sol, data())
    if status != "solver_error":
        return sol
    P, q, A, b, cones = data()
    for retry in RETRIES:
        again = clarabel.DefaultSolver(P, q, A, b, cones, settings(False, **retry)).solve()
        if status_of(again) != "solver_error":
            return again
    if all(isinstance(c, clarabel.NonnegativeConeT) for c in cones):
        found = active_set(P, q, A, b)
        if found is not None:
            return found
    return sol


@dataclass(frozen=True)
class ActiveSetAnswer:
    """An answer in the attributes of Clarabel's own solution that the package reads."""

    x: Array  # the variables
    z: Array  # the multipliers of A x <= b (>= 0), as Clarabel's z of the nonnegative cone
    s: Array  # b - A x (>= 0)
    obj_val: float  # 1/2 x'P x + q'x
    iterations: int
    solve_time: float  # [s]
    status: str = "ActiveSetSolved"


def active_set(P: Any, q: Array, A: Any, b: Array) -> ActiveSetAnswer | None:
    """``min 1/2 x'P x + q'x`` subject to ``A x <= b`` by DAQP (a dual active-set method, exact
    on programs without an interior), or None where it finds no optimum. ``P`` holds the upper
    triangle, as Clarabel takes it, and may be singular (min_effort's is of rank one): a negative
    ``eps_prox`` lets DAQP turn to proximal iterations where it is (of 2000 random QPs, half of
    them singular, none then missed the optimality conditions; 4 did without)."""
    upper = _scipy(P).toarray()
    H = upper + upper.T - np.diag(np.diag(upper))
    a = np.ascontiguousarray(_scipy(A).toarray())
    b = np.ascontiguousarray(b, dtype=float)
    x, _, flag, info = daqp.solve(H, np.ascontiguousarray(q, dtype=float), a, b, np.full(len(b), -1e30), eps_prox=-1.0)
    if flag != 1:
        return None
    x = np.asarray(x)
    value = float(0.5 * x @ H @ x + q @ x)
    z = np.maximum(np.asarray(info["lam"]), 0.0)
    return ActiveSetAnswer(x, z, b - a @ x, value, int(info["iterations"]), float(info["solve_time"]))


def _scipy(m: Any) -> sparse.csc_matrix:
    return m if sparse.issparse(m) else sparse.csc_matrix((m.data, m.indices, m.indptr), shape=m.shape)


def csc(m: Array) -> Csc:
    """Dense → CSC straight from the nonzero pattern (exact zeros dropped), in one compiled call: a
    new geometry's set-up pays it for ``A`` and ``P``, and in numpy it is six calls."""
    data, indices, indptr = kernel.csc(np.ascontiguousarray(m, dtype=float))
    return Csc(data, indices, indptr, m.shape)


def _in_cones(z: Array, cones: tuple[tuple[str, int], ...], tol: float = 1e-9) -> bool:
    start = 0
    for kind, dim in cones:
        v = z[start : start + dim]
        start += dim
        if kind == "nonneg" and v.min(initial=0.0) < -tol:
            return False
        if kind == "soc" and np.linalg.norm(v[1:]) > v[0] + tol:
            return False
    return True


def clarabel_data(program: ConeProgram) -> Data:
    """The program in the form Clarabel's constructor takes: ``(P, q, A, b, cones)``, P's upper
    triangle (the benchmark's floors time Clarabel on it, made beforehand)."""
    n = len(program.q)
    P = csc(np.triu(program.P)) if program.P is not None else Csc.zeros(n, n)
    return P, program.q, csc(program.A), program.b, [CONES[kind](dim) for kind, dim in program.cones]


def _solution(program: ConeProgram, sol: object | None, offset: float) -> Solution:
    """A backend :class:`Solution` from Clarabel's (None: a program with no variables)."""
    if sol is None:  # nothing to choose: the limits hold or they do not
        ok = _in_cones(program.b, program.cones)
        status = "optimal" if ok else "infeasible"
        return Solution(status, np.zeros(0) if ok else None, offset if ok else None, 0, 0.0, "clarabel", "no variables")
    raw = str(sol.status).split(".")[-1]  # type: ignore[attr-defined]
    status = STATUS.get(raw, "solver_error")  # status_of(sol), its name made once
    y = value = None
    if status == "optimal":
        x = np.asarray(sol.x)  # type: ignore[attr-defined]
        y = x[: program.n_y]
        mi = program.margin_index
        value = float(x[mi]) if mi is not None else float(sol.obj_val) + offset  # type: ignore[attr-defined]
    return Solution(status, y, value, sol.iterations, sol.solve_time, "clarabel", raw, sol)  # type: ignore[attr-defined]


def solve_program(program: ConeProgram) -> Solution:
    """Set up and solve one cone program."""
    if len(program.q) == 0:
        return _solution(program, None, program.offset)
    data = clarabel_data(program)
    sol = clarabel.DefaultSolver(*data, settings(persistent=False)).solve()
    return _solution(program, answered(sol, lambda: data), program.offset)


def solve(problem: GraspProblem) -> Solution:
    """Solve a stated problem's program (:func:`..assembly.stated`)."""
    assert problem.program is not None, "a problem stated without its rows"
    return solve_program(problem.program)


class PersistentSolver:
    """One set-up Clarabel solver for a :class:`ParametricProgram`, updated per call.

    Every answer is an updated solver's: a set-up solver's first solve differs from its updated
    ones in the last bits, and an answer must not depend on whether its grasp was cached. Thread-
    safe: a call that finds the solver busy sets up a solver of its own, updated the same way.
    """

    def __init__(self, parametric: ParametricProgram):
        self.parametric = parametric
        self._lock = threading.Lock()
        self._solver: clarabel.DefaultSolver | None = None

    def _read(self, sol: Solution) -> Solution:
        """The solution in the problem's own variables (a program stated in other coordinates)."""
        back = self.parametric.coordinates
        if back is None or sol.y is None:
            return sol
        return dataclasses.replace(sol, y=back @ sol.y)

    def solve(self, theta: Array) -> Solution:
        """The program at ``θ = (t0, y0, u_w)`` (:meth:`.ParametricProgram.data_at`)."""
        q, b, offset = self.parametric.data_at(theta)
        program = self.parametric.program  # its n_y and margin_index hold; q, b are per call
        if len(q) == 0:
            return self._read(solve_program(dataclasses.replace(program, q=q, b=b, offset=offset)))
        if not self._lock.acquire(blocking=False):
            return self._read(_solution(program, _updated(None, program, q, b)[1], offset))
        try:
            self._solver, sol = _updated(self._solver, program, q, b)
            return self._read(_solution(program, sol, offset))
        finally:
            self._lock.release()


def _updated(
    solver: clarabel.DefaultSolver | None, program: ConeProgram, q: Array, b: Array
) -> tuple[clarabel.DefaultSolver, Any]:
    """``solver`` (set up now when None) updated with ``q`` and ``b`` and solved (see :func:`answered`)."""

    def data() -> Data:  # the program in Clarabel's form, made only for a set-up or a retry, not per call
        return clarabel_data(dataclasses.replace(program, q=q, b=b))

    if solver is None:
        solver = clarabel.DefaultSolver(*data(), settings(True))
    solver.update(q=q, b=b)
    return solver, answered(solver.solve(), data)
