"""``solve``: the best contact forces the joints can reach, and how to reach them (DESIGN.md §4, §6.4)."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from .analysis import analysis_of
from .backends import Solution, backend
from .compiled import CompiledGrasp, compiled_of
from .diagnosis import diagnose, equilibrium_entry
from .errors import SolverError
from .linalg import Array
from .margins import ContactForces, contact_forces, grasp_margin
from .problem import build_problem, parameters, subspace_basis
from .spec import GraspSpec, parse_spec

#: A margin this far below zero [N] is round-off of a grasp at the edge of its cones.
HOLD_TOLERANCE = 1e-7


def _optimise(
    spec: GraspSpec, compiled: CompiledGrasp, t0: Array, y0: Array
) -> tuple[Solution, Array, list[dict[str, Any]]]:
    """Run the backend; when the limits cannot hold, diagnose and solve the widened problem.

    Clarabel runs on the compiled program (only ``q`` and ``b`` change); the other
    backends, the diagnosis and the widened problem state the problem afresh.
    """
    d, subspace = compiled.decomposition, compiled.subspace
    problem = None if spec.solver == "clarabel" else build_problem(spec, d, subspace)
    sol = compiled.clarabel.solve(t0, y0) if problem is None else backend(spec.solver)(problem)
    if sol.status == "optimal" and sol.y is not None:
        return sol, sol.y, []
    if sol.status == "unbounded":
        return sol, y0, []
    # infeasible, or a numerical failure that may be an uncertified infeasibility:
    # the violation program (a well-posed LP) tells which limits block
    problem = problem or build_problem(spec, d, subspace)
    slack, report = diagnose(problem, spec.joint_names)
    if not report:
        return sol, y0, []
    # the objective and solver fields then describe the widened problem's solve
    best = backend(spec.solver)(problem.relaxed(slack))
    if best.y is None:
        return dataclasses.replace(sol, status="infeasible"), y0, report
    return dataclasses.replace(best, status="infeasible"), best.y, report


def _message(status: str, holds: bool, margin: float | None, weakest: str | None, report: list[dict]) -> str:
    if status == "infeasible":
        return "the hard limits cannot all hold: " + "; ".join(r["message"] for r in report)
    if status == "unbounded":
        return "the objective is unbounded: bound limits.normal_force from above, or the joint torques"
    if status == "solver_error":
        return "the solver failed; the forces shown are the current ones"
    if margin is None:
        return "no contact has a friction limit (all are complete contacts)"
    if holds:
        return f"the grasp holds: worst margin {margin:.4g} N, at {weakest}"
    return f"the grasp slips: {weakest} slips first (margin {margin:.4g} N)"


def _contacts(names: list[str], c: ContactForces) -> list[dict[str, Any]]:
    margins = [None if np.isnan(v) else v for v in c.margin.tolist()]
    rows = zip(
        names,
        c.force.tolist(),
        c.moment.tolist(),
        c.normal_force.tolist(),
        c.tangential_force.tolist(),
        c.normal_moment.tolist(),
        margins,
        strict=True,
    )
    keys = ("name", "force", "moment", "normal_force", "tangential_force", "normal_moment", "margin")
    return [dict(zip(keys, row, strict=True)) for row in rows]


def _result(spec: GraspSpec, compiled: CompiledGrasp) -> dict[str, Any]:
    d, subspace = compiled.decomposition, compiled.subspace
    w = spec.wrench()
    t0, y0 = parameters(spec, d, subspace)
    basis = subspace_basis(d, subspace)
    sol, y, report = _optimise(spec, compiled, t0, y0)
    unbalanced = d.unbalanced_load(w)
    status = sol.status
    if unbalanced.any():  # reported, not projected away: no contact force can hold it
        status = "infeasible"
        report.insert(0, equilibrium_entry(unbalanced))
    load = d.load_part(w)
    t = t0 + basis @ y
    forces = contact_forces(d.matrices, t)
    names = [c.name for c in spec.contacts]
    margin, weakest = grasp_margin(names, forces)
    holds = status == "optimal" and (margin is None or margin >= -HOLD_TOLERANCE)
    active = subspace == "active"
    dy = y - y0
    return {
        "name": spec.name,
        "status": status,
        "holds": holds,
        "margin": margin,
        "weakest_contact": weakest,
        "slips_first": None if holds or margin is None or margin >= 0 else weakest,
        "message": _message(status, holds, margin, weakest, report),
        "infeasibility": report,
        "analysis": analysis_of(d, spec, unbalanced),
        "t": t.tolist(),
        "parts": {
            "load": load.tolist(),
            "active": (basis @ y).tolist(),
            "preload": (t0 - load).tolist(),
        },
        "y": y.tolist(),
        "y0": y0.tolist(),
        "contacts": _contacts(names, forces),
        "joint_displacement": (d.active_to_joints @ dy).tolist() if active else None,
        "object_displacement": (d.active_to_object @ dy).tolist() if active else None,
        "joint_torques": (d.matrices.J.T @ t).tolist(),
        "objective": {"kind": spec.objective.kind, "value": sol.value},
        "solver": {
            "backend": sol.backend,
            "status": sol.raw_status,
            "iterations": sol.iterations,
            "solve_time_s": sol.solve_time,
        },
    }


def solve(spec: GraspSpec | dict[str, Any] | str | bytes, subspace: str = "active") -> dict[str, Any]:
    """Optimise the contact forces of a grasp over its active internal forces.

    Parameters
    ----------
    spec
        A grasp spec (dict, JSON text or :class:`GraspSpec`).
    subspace
        ``"active"`` (default: only what the joints control moves, the preload
        is held) or ``"internal"`` (every internal force moves: what an
        analysis that ignores the hand's defectivity would promise; no ``Δq``).

    Returns
    -------
    The result of DESIGN.md §6.4 as a JSON-ready dict.

    Raises
    ------
    SpecError
        A malformed spec, naming the field.
    SolverNotFound, SolverError
        The backend is missing, or failed for reasons not of the grasp.
    """
    start = time.perf_counter()
    if subspace not in ("active", "internal"):
        raise ValueError(f"subspace must be 'active' or 'internal', got {subspace!r}")
    s = parse_spec(spec)
    try:
        result = _result(s, compiled_of(s, subspace))
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"numerical failure: {exc}; check the spec's scales", field="spec") from exc
    result["solver"]["total_time_s"] = time.perf_counter() - start
    return result
