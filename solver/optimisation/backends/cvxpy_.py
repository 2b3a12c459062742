"""The reference formulation, written the way the mathematics reads, in cvxpy.

It states docs/method.md, the optimisation from the problem's affine terms directly (``t = t0 + E y``,
one cone per contact: :mod:`solver.optimisation.statement`), independently of the rows the kernel
writes (:mod:`solver.optimisation.assembly`): tests hold the fast path against it, and it is the
place to try an objective before it is assembled by hand. Rebuilt per call.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import cvxpy as cp
import numpy as np

from ..problem import GraspProblem
from ..statement import Affine, ContactTerms, Statement, statement_of
from . import Solution

_STATUS = {
    cp.OPTIMAL: "optimal",
    cp.OPTIMAL_INACCURATE: "optimal",
    cp.INFEASIBLE: "infeasible",
    cp.INFEASIBLE_INACCURATE: "infeasible",
    cp.UNBOUNDED: "unbounded",
    cp.UNBOUNDED_INACCURATE: "unbounded",
}


def _margin_constraint(c: ContactTerms, at: Callable, s: cp.Expression | float, facets: int | None) -> list:
    fn = at(c.normal)
    if c.model == "frictionless":
        return [fn >= s]
    u = at(c.cone)  # (f·o1, f·o2[, (μ/γ) m_n])
    if facets is None:
        return [cp.norm(u) <= c.friction * fn - s]
    # inscribed pyramid: every facet of the m-gon, plus the torsion term for soft fingers
    th = (2 * np.arange(facets) + 1) * np.pi / facets
    cos = np.cos(np.pi / facets)
    tangential = np.cos(th)[:, None] * u[0] + np.sin(th)[:, None] * u[1]
    torsion = cp.abs(u[2]) if c.model == "soft_finger" else 0.0
    return [tangential + cos * torsion <= cos * (c.friction * fn - s)]


def _sum_squares(v: cp.Expression) -> cp.Expression | float:
    return 0.0 if v.size == 0 else cp.sum_squares(v)  # with e = 0 a term may be empty


def build(p: GraspProblem) -> tuple[cp.Problem, cp.Variable, cp.Variable | None]:
    """The cvxpy problem, its ``y`` and (for ``max_margin``) its margin variable: the objective,
    margin and slack are ``p``'s, the terms its statement's."""
    if isinstance(p, Statement):
        st = p
    else:
        assert p.source is not None, "a problem stated for no load (assembly.stated states one)"
        st = statement_of(*p.source)
    y = cp.Variable(max(p.e, 1))  # cvxpy has no empty variables; with e = 0 it stays unused

    def at(f: Affine) -> cp.Expression:
        """An affine function of y, as a cvxpy expression."""
        return f.a @ y[: p.e] + f.c if p.e else cp.Constant(f.c)

    sl = p.slack
    s = cp.Variable() if p.maximises_margin else p.margin - (sl.margin if sl else 0.0)
    cons = []
    for c in st.contacts:
        if c.has_margin:
            cons += _margin_constraint(c, at, s, p.pyramid_facets)
    for i, c in enumerate(st.contacts):
        fn = at(c.normal)
        if c.model != "complete":
            cons.append(fn >= p.f_min - (sl.lower[i] if sl else 0.0))
        if p.f_max is not None:
            cons.append(fn <= p.f_max + (sl.upper[i] if sl else 0.0))
    for b, box in enumerate(st.boxes):  # lower ≤ f(y) ≤ upper, widened by the slack
        f = at(box.f)
        lower = box.lower - (sl.boxes[b][0] if sl else 0.0)
        upper = box.upper + (sl.boxes[b][1] if sl else 0.0)
        for j in range(len(lower)):
            if np.isfinite(upper[j]):
                cons.append(f[j] <= upper[j])
            if np.isfinite(lower[j]):
                cons.append(f[j] >= lower[j])
    objective: cp.Maximize | cp.Minimize
    if p.maximises_margin:
        objective = cp.Maximize(s)
    elif p.kind == "min_force" and p.norm == "normal_sum":
        objective = cp.Minimize(sum(at(c.normal) for c in st.contacts))
    elif p.kind == "min_force":
        objective = cp.Minimize(_sum_squares(at(st.t)))  # ‖t‖²
    elif p.kind == "min_effort":
        objective = cp.Minimize(_sum_squares(at(st.torque)))  # ‖J^T t‖²
    else:
        objective = cp.Minimize(_sum_squares(at(st.change)))  # ‖y − y0‖²
    return cp.Problem(objective, cons), y, s if isinstance(s, cp.Variable) else None


def solve(problem: GraspProblem) -> Solution:
    start = time.perf_counter()
    prob, y, s = build(problem)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError as exc:  # a numerical failure is a status, not an exception
        return Solution("solver_error", None, None, None, time.perf_counter() - start, "cvxpy", str(exc))
    status = _STATUS.get(prob.status, "solver_error")
    stats = prob.solver_stats
    found = status == "optimal" and (problem.e == 0 or y.value is not None)
    yv = np.asarray(y.value)[: problem.e] if found and problem.e else (np.zeros(0) if found else None)
    value = (float(s.value) if s is not None else float(prob.value)) if found else None  # type: ignore[arg-type]
    iterations = stats.num_iters if stats is not None else None
    solve_time = stats.solve_time if stats is not None and stats.solve_time else time.perf_counter() - start
    return Solution(status, yv, value, iterations, solve_time, "cvxpy", str(prob.status))
