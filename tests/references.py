"""Reference formulations in cvxpy, written from the definitions (DESIGN §4, §6.3, §8, §9),
not from the package's problem or program: the tests hold graspopt's programs against them.

The tangential force is ``f − (n·f) n``, whatever tangents the package chose; the
load's part is ``−G_K^+ w`` with ``G_K^+`` read off the decomposition column by column.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np
from graspopt.solver import GraspSpec, decompose, grasp_matrices, parse_spec


def grasp(spec: dict[str, Any]) -> tuple[GraspSpec, Any, Any]:
    """``(spec, matrices, decomposition)`` of a spec."""
    s = parse_spec(spec)
    m = grasp_matrices(s)
    return s, m, decompose(m)


def load_force(d: Any, m: Any, load: Any) -> tuple[Any, list]:
    """``(−G_K^+ w, [equilibrium constraint])`` for a load (a 6-vector or an expression).

    ``−G_K^+ w`` balances only a load in R(G), so the rest of it must be zero. Round-off
    entries are zeroed: Clarabel would scale a row of 1e-14 up into a real constraint.
    """
    G_pinv = -d.load_part(np.eye(6))  # load_part(w) = −G_K^+ w
    t = -(G_pinv @ load)
    t = cp.Constant(t) if isinstance(t, np.ndarray) else t  # with no variable at all, still an expression
    outside = np.eye(6) - m.G @ G_pinv
    outside[np.abs(outside) < 1e-9] = 0.0
    return t, ([cp.Constant(outside) @ load == 0] if outside.any() else [])


def contact_constraints(s: GraspSpec, m: Any, t: Any, margin: Any, kappa: float = 1.0) -> list:
    """Every contact's margin ≥ ``margin`` (a number or a variable [N]), its normal-force limits,
    and the joint-torque bounds, on ``t``; ``kappa`` scales every μ."""
    f_min, f_max = s.limits.normal_force
    cons = []
    for i, c in enumerate(s.contacts):
        blk, n = m.blocks[i], m.normals[i]
        f = t[blk]
        if c.model == "frictionless":
            fn = f[0]
            cons += [fn >= margin, fn >= f_min]
        else:
            fn = n @ f[:3]
            if c.model != "complete":
                cons.append(fn >= f_min)
                mu = kappa * c.friction
                tangential = f[:3] - fn * n
                if c.model == "soft_finger":
                    tangential = cp.hstack([tangential, (mu / c.torsional_friction) * f[3]])
                cons.append(cp.norm(tangential) <= mu * fn - margin)
        if f_max is not None:
            cons.append(fn <= f_max)
    if s.limits.joint_torque is not None:
        tau = np.resize(np.asarray(s.limits.joint_torque, dtype=float), m.J.shape[1])
        cons += [m.J.T @ t <= tau, m.J.T @ t >= -tau]
    return cons


def solved(prob: cp.Problem) -> str:
    """Solve with Clarabel; the status, or ``solver_error`` when the reference's own numerics fail."""
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:
        return "solver_error"
    return str(prob.status)
