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
    and the joint-torque bounds, on ``t``; ``kappa`` scales every contact's friction, μ and a soft
    finger's γ alike (docs/quality.md): ``‖(f_t, (μ/γ) m_n)‖ ≤ κ μ f_n − margin``."""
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
                tangential = f[:3] - fn * n
                if c.model == "soft_finger":  # (κμ)/(κγ) = μ/γ
                    tangential = cp.hstack([tangential, (c.friction / c.torsional_friction) * f[3]])
                cons.append(cp.norm(tangential) <= kappa * c.friction * fn - margin)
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


def held_constraints(spec: dict[str, Any], load: Any, subspace: str, kappa: float = 1.0) -> tuple[list, Any]:
    """cvxpy constraints of ``t = −G_K^+ w + B y + P s0`` holding ``load`` (an expression of the
    wrench, or a 6-vector), every margin ≥ m, every limit met; ``kappa`` scales every contact's friction."""
    s, m, d = grasp(spec)
    basis = d.A if subspace == "internal" else d.E
    t, cons = load_force(d, m, load)
    if s.current_forces is not None and subspace == "active":
        t = t + d.P @ d.preload_coordinates(np.asarray(s.current_forces))
    if basis.shape[1]:
        y = cp.Variable(basis.shape[1])
        t = t + basis @ y
    return cons + contact_constraints(s, m, t, s.objective.margin or 0.0, kappa), t


def reference_held(
    spec: dict[str, Any], subspace: str, kappa: float = 1.0, load: np.ndarray | None = None
) -> bool | None:
    """Whether the spec's load (or ``load``) is held at friction scale ``kappa`` (cvxpy);
    None when the reference's own solver fails (then it has no word on it)."""
    load = parse_spec(spec).wrench() if load is None else load
    cons, _ = held_constraints(spec, load, subspace, kappa)
    prob = cp.Problem(cp.Minimize(0), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:
        return None
    return prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


class NoWord(Exception):
    """The reference's own solver failed on one of its programs: it has no word on this grasp."""


def reference_min_friction(spec: dict[str, Any], subspace: str, tolerance: float) -> float | None:
    """The infimum of the friction scales ``κ`` that hold the spec's load, by bisection on
    :func:`reference_held` (0 when ``κ = 0`` holds, None when 1024 does not; scales below 2⁻¹⁰
    are not tried, as in docs/quality.md). Raises :class:`NoWord` when cvxpy's solver fails."""

    def held(kappa: float) -> bool:
        found = reference_held(spec, subspace, kappa)
        if found is None:
            raise NoWord(kappa)
        return found

    if held(0.0):
        return 0.0
    lo, hi = 0.0, 1.0
    while not held(hi):
        if hi >= 1024.0:
            return None
        lo, hi = hi, 2.0 * hi
    while lo == 0.0 and hi > 2.0**-10:
        lo, hi = (0.0, hi / 2) if held(hi / 2) else (hi / 2, hi)
    while lo > 0.0 and hi - lo > tolerance * hi:
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if held(mid) else (mid, hi)
    return hi


def load_motion(spec: GraspSpec, m: Any) -> np.ndarray:
    """The object's displacement under the load change from the reference state, the joints'
    set-points held: ``G K G^T Δu = Δw`` with ``Δw = w − w_c``, ``w_c = −G t_c`` the load the
    current forces balance (none: the unloaded state). G must have rank 6."""
    change = spec.wrench()
    if spec.current_forces is not None:
        change = change + m.G @ np.asarray(spec.current_forces)
    return np.linalg.solve(m.G @ m.K @ m.G.T, change)


def reference_over_every_dq(spec: dict[str, Any]) -> tuple[str, float | None, Any]:
    """The solve's optimum over every joint displacement within the bounds (cvxpy), written from
    the definitions: ``Δq`` and ``Δu`` both free, ``Δt = K (J Δq − G^T Δu)`` with ``G Δt = 0``,
    ``t = −G_K^+ w + P s0 + E y0 + Δt`` in every cone and limit, ``|Δq_j| ≤ d_j``, the object's
    bounds on its whole displacement ``Δu + (G K G^T)^{-1} Δw`` (:func:`load_motion`; G of rank
    6). ``(status, objective value, Δq variable)``; the value is the solve's own: the worst
    margin for max_margin, else the minimised objective."""
    s, m, d = grasp(spec)
    q = m.J.shape[1]
    dq, du = cp.Variable(q), cp.Variable(6)
    dt = m.K @ (m.J @ dq - m.G.T @ du)
    t, cons = load_force(d, m, s.wrench())
    y0 = np.zeros(d.e)
    if s.current_forces is not None:
        current = np.asarray(s.current_forces)
        y0 = d.active_coordinates(current)
        t = t + d.P @ d.preload_coordinates(current) + d.E @ y0
    t = t + dt
    cons.append(m.G @ dt == 0)
    kind = s.objective.kind
    margin = cp.Variable() if kind == "max_margin" else (s.objective.margin or 0.0)
    cons += contact_constraints(s, m, t, margin)
    lim = s.limits
    if lim.joint_displacement is not None:
        bound = np.resize(np.asarray(lim.joint_displacement, dtype=float), q)
        cons += [dq <= bound, dq >= -bound]
    moved = lim.object_displacement
    whole = du + load_motion(s, m) if moved is not None else du
    if moved is not None and moved.translation is not None:
        cons += [whole[:3] <= moved.translation, whole[:3] >= -moved.translation]
    if moved is not None and moved.rotation is not None:
        cons += [whole[3:] <= moved.rotation, whole[3:] >= -moved.rotation]
    if kind == "max_margin":
        objective = cp.Maximize(margin)
    elif kind == "min_force" and s.objective.norm == "normal_sum":
        normals = [m.normals[i] @ t[m.blocks[i]][:3] if c.model != "frictionless" else t[m.blocks[i]][0]
                   for i, c in enumerate(s.contacts)]  # fmt: skip
        objective = cp.Minimize(sum(normals))
    elif kind == "min_force":
        objective = cp.Minimize(cp.sum_squares(t))
    elif kind == "min_effort":
        objective = cp.Minimize(cp.sum_squares(m.J.T @ t))
    else:  # ‖y − y0‖², y − y0 the coordinates of Δt in E
        objective = cp.Minimize(cp.sum_squares(np.linalg.pinv(d.E) @ dt) if d.e else 0.0)
    prob = cp.Problem(objective, cons)
    status = solved(prob)
    return status, None if prob.value is None else float(prob.value), dq
