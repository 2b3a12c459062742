"""qpsolvers' LP/QP solvers (OSQP, HiGHS, SCS, …) on the linearised (pyramid) program.

An answer is only returned as found when its KKT residuals (primal, dual,
duality gap, from qpsolvers) are within :data:`ACCURACY` of the data's scale:
first-order methods (OSQP, SCS) can stop early at a point that is neither
feasible nor optimal (seen: OSQP's margin −0.053 N where the exact answer is
−0.469 N). Such an answer is re-solved by Clarabel's interior-point method on
the same program, and the result says so in ``solver.status``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
import warnings
from typing import Any

import numpy as np
import qpsolvers
from scipy import sparse

from ...model.errors import SolverError, SolverNotFound
from ..cone import ConeProgram
from ..problem import GraspProblem
from . import Solution
from .clarabel_ import solve_program


@contextlib.contextmanager
def _quiet_stdout():
    """Silence what C++ code prints on file descriptor 1 (our stdout carries JSON)."""
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _silence_highs_banner() -> None:
    # HiGHS prints a banner on its first instance in a process, whatever its options
    try:
        import highspy
    except ImportError:
        return
    with _quiet_stdout():
        highspy.Highs()


_silence_highs_banner()

#: Each backend's own wall-clock limit [s]: a first-order or simplex method that stalls on a
#: degenerate program (HiGHS was seen to loop) stops and the interior-point method answers.
TIME_LIMIT_S = 5.0
_TIME_LIMIT: dict[str, dict[str, Any]] = {
    "highs": {"time_limit": TIME_LIMIT_S},
    "osqp": {"time_limit": TIME_LIMIT_S},
    "scs": {"time_limit_secs": TIME_LIMIT_S},
}

#: Largest KKT residual accepted, relative to 1 + the largest entry of the program's data.
ACCURACY = 1e-6


def _inaccuracy(sol: qpsolvers.Solution, program: ConeProgram) -> str | None:
    """None when the answer is accurate; else what was wrong with it, in words."""
    scale = 1.0 + max(float(np.abs(program.b).max(initial=0.0)), float(np.abs(program.q).max(initial=0.0)))
    try:
        residuals = (sol.primal_residual(), sol.dual_residual(), sol.duality_gap())
    except (TypeError, ValueError):  # a backend that reports no duals cannot be checked: re-solve
        return "no dual solution to check"
    if all(np.isfinite(r) and r <= ACCURACY * scale for r in residuals):
        return None
    return "residuals primal {:.2g}, dual {:.2g}, gap {:.2g}".format(*residuals)


def solve(problem: GraspProblem, solver: str) -> Solution:
    """Solve with qpsolvers' ``solver``; needs every constraint linear (``friction_model: pyramid``)."""
    if solver not in qpsolvers.available_solvers:
        raise SolverNotFound(f"qpsolvers has no {solver!r} here; available: {', '.join(qpsolvers.available_solvers)}")
    program = problem.program
    assert program is not None, "a problem stated without its rows"
    if not program.is_linear:
        raise SolverError(
            f"solver {solver!r} takes linear constraints only: "
            "use friction_model {'kind': 'pyramid'}, or solver 'clarabel' for the exact cones"
        )
    n = len(program.q)
    if n == 0:  # nothing to choose (e = 0): the limits hold or not; OSQP and SCS refuse such programs
        return dataclasses.replace(solve_program(program), backend=f"qpsolvers:{solver}")
    P = sparse.csc_matrix(program.P) if program.P is not None else sparse.csc_matrix((n, n))
    qp = qpsolvers.Problem(P, program.q, sparse.csc_matrix(program.A), program.b)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sol = qpsolvers.solve_problem(qp, solver=solver, **_TIME_LIMIT.get(solver, {}))
    except Exception as exc:  # noqa: BLE001 - third-party failure, re-raised as ours
        raise SolverError(f"{solver} failed: {exc}") from exc
    elapsed = time.perf_counter() - start
    name = f"qpsolvers:{solver}"
    said = "; ".join(str(w.message) for w in caught) or "found"  # e.g. OSQP's inaccurate exits
    if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)):
        wrong = _inaccuracy(sol, program)
        if wrong is not None:  # never returned as if exact: the interior-point method answers instead
            exact = solve_program(program)
            why = f"{solver}'s answer was inaccurate ({wrong}); re-solved by clarabel: {exact.raw_status}"
            return dataclasses.replace(exact, backend="clarabel", raw_status=why, solve_time=elapsed + exact.solve_time)
        x = np.asarray(sol.x)
        mi = program.margin_index
        # the objective from x itself: some backends (HiGHS) report none
        quad = 0.5 * float(x @ program.P @ x) if program.P is not None else 0.0
        value = float(x[mi]) if mi is not None else quad + float(program.q @ x) + program.offset
        return Solution("optimal", x[: program.n_y], value, None, elapsed, name, said)
    # qpsolvers does not say why; an interior-point solver's certificate does
    status = solve_program(program).status
    why = status if status in ("infeasible", "unbounded") else "solver_error"
    return Solution(why, None, None, None, elapsed, name, said if caught else "not found")
