"""The preload-design program (docs/design.md): one SOCP over the preload and every load.

For loads ``w_1 … w_K``, one preload ``s`` (coordinates in R(P)) and active
coordinates ``y_k`` per load::

    t_k = −G_K^+ w_k + E y_k + P s

    max_margin   max s_min   s.t.  margin_i(t_k) ≥ s_min ∀ i, k,  limits hold ∀ k
    min_preload  min Σ_i f_n,i(P s)  s.t.  margin_i(t_k) ≥ m ∀ i, k,  limits hold ∀ k

with ``p + K e (+ 1)`` variables. Each load's rows are the solve's own parametric program
(:func:`solver.optimisation.assembly.parametric_of`, over ``θ = (t0, y0, u_w)``) at
``t0 = −G_K^+ w_k + P s``: the columns of ``t0`` times ``P`` become
the preload's, the same for every load; ``y_k`` has a block of its own. The
matrix is assembled sparse, so a long list of loads costs memory in proportion.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import clarabel
import numpy as np
from scipy import sparse

from ..kinematics.grasp import grasp_of
from ..linalg import Array
from ..model.spec import GraspSpec
from ..optimisation.assembly import parametric_of
from ..optimisation.backends.clarabel_ import CONES, answered, settings, status_of
from ..optimisation.problem import GraspProblem, coordinates_of, load_displacement_of, problem_of
from ..subspaces.decomposition import Decomposition

OBJECTIVES = ("max_margin", "min_preload")


@dataclass(frozen=True)
class DesignProgram:
    """``min qᵀx  s.t.  b − A x ∈ K`` over ``x = (s, y_1, …, y_K[, s_min])``."""

    q: Array
    A: sparse.csc_matrix
    b: Array
    cones: tuple[tuple[str, int], ...]
    p: int
    e: int
    loads: int
    has_margin: bool  # the last variable is s_min
    problem: GraspProblem  # one load's problem (parametric), for its contacts and limits

    def held(self, s: Array) -> DesignProgram:
        """The same program with the preload fixed at ``s``: its optimum is the worst over the
        loads of each load's own best margin (the loads no longer share anything)."""
        A = self.A[:, self.p :]
        q = self.q[self.p :]
        return dataclasses.replace(self, q=q, A=sparse.csc_matrix(A), b=self.b - self.A[:, : self.p] @ s, p=0)

    def split(self, x: Array) -> tuple[Array, Array, float | None]:
        """``(s (p,), y (K, e), s_min)`` of a solution."""
        p, e, K = self.p, self.e, self.loads
        return x[:p], x[p : p + K * e].reshape(K, e), float(x[-1]) if self.has_margin else None


def design_program(
    spec: GraspSpec, d: Decomposition, loads: Array, objective: str = "max_margin", margin: float = 0.0
) -> DesignProgram:
    """The design program of a validated spec for the loads (K, 6) [N, N·m]."""
    kind = "max_margin" if objective == "max_margin" else "min_change"
    g = grasp_of(spec)
    problem = problem_of(g, d, "active", parametric=True)
    problem = dataclasses.replace(problem, kind=kind, margin=0.0 if objective == "max_margin" else margin)
    if kind == "max_margin" and not problem.maximises_margin:  # no contact has a margin: limits only
        problem = dataclasses.replace(problem, kind="min_change")
    full = parametric_of(g, d, "active", (kind, problem.margin))
    prog = full.program
    e, l, K = prog.n_y, d.matrices.G.shape[1], len(loads)
    A_y = prog.A[:, :e]
    A_t, A_y0, A_u = full.theta_blocks(l)
    y0, _ = coordinates_of(d, g.current_forces)
    # each load's constant rows, at its load part, the current y0 and its object displacement
    moved = [load_displacement_of(d, "active", wk, g.current_forces) for wk in loads]
    b = np.concatenate(
        [prog.b - A_t @ d.load_part(wk) - A_y0 @ y0 - A_u @ u for wk, u in zip(loads, moved, strict=True)]
    )
    column_blocks = [sparse.kron(np.ones((K, 1)), sparse.csc_matrix(A_t @ d.P)), sparse.kron(sparse.eye(K), A_y)]
    has_margin = prog.margin_index is not None
    if has_margin:
        column_blocks.append(sparse.kron(np.ones((K, 1)), sparse.csc_matrix(prog.A[:, e : e + 1])))
    n = d.p + K * e + (1 if has_margin else 0)
    q = np.zeros(n)
    if has_margin:
        q[-1] = -1.0  # maximise s_min
    elif objective == "min_preload":
        # Σ_i f_n,i of the preload: the least squeeze's objective over t0 (its rows' θ part), through P
        q[: d.p] = parametric_of(g, d, "active", ("normal_sum", margin)).q_t[:l] @ d.P
    return DesignProgram(
        q, sparse.hstack(column_blocks, format="csc"), b, prog.cones * K, d.p, e, K, has_margin, problem
    )


@dataclass(frozen=True)
class DesignSolution:
    status: str  # optimal, infeasible, unbounded, solver_error
    x: Array | None
    iterations: int
    solve_time: float  # Clarabel's own [s]
    raw_status: str


def solve_design(program: DesignProgram) -> DesignSolution:
    """Set up Clarabel on the design program and solve it."""
    n = len(program.q)
    if n == 0:  # nothing to choose: every load's limits hold or not
        return DesignSolution("optimal", np.zeros(0), 0, 0.0, "no variables")
    data = (sparse.csc_matrix((n, n)), program.q, program.A, program.b, [CONES[k](dim) for k, dim in program.cones])
    sol = answered(clarabel.DefaultSolver(*data, settings(False)).solve(), lambda: data)
    raw = str(sol.status).split(".")[-1]
    status = status_of(sol)
    x = np.asarray(sol.x) if status == "optimal" else None
    return DesignSolution(status, x, sol.iterations, sol.solve_time, raw)
