"""Why a grasp is infeasible: which hard limit blocks, and by how much.

The violation program (:func:`solver.program.violation_program`) finds the
least total widening of the limits that admits a solution; each limit that
must widen is reported with its amount, and the widened problem is then
solved with the caller's objective to give the best reachable grasp.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .backends.clarabel_ import solve_program
from .errors import SolverError
from .problem import GraspProblem, Slack
from .program import violation_program

#: Widenings below this [N or N·m] are round-off, not a blocking limit.
TOLERANCE = 1e-6


def _entry(p: GraspProblem, kind: str, index: int, v: float, joint_names: list[str]) -> dict[str, Any]:
    if kind == "margin":
        return {
            "constraint": "objective.margin",
            "kind": kind,
            "violation": v,
            "unit": "N",
            "message": f"the best reachable margin is {p.margin - v:.4g} N, below the required {p.margin:.4g} N",
        }
    if kind.startswith("joint_torque"):
        name, bound = joint_names[index], p.torque_bound[index]  # type: ignore[index]
        side = "+" if kind.endswith("max") else "-"
        return {
            "constraint": f"limits.joint_torque[{index}]",
            "kind": kind,
            "joint": name,
            "violation": v,
            "unit": "N·m or N",
            "message": f"joint {name} would need τ = {side}{bound + v:.4g}, beyond its bound ±{bound:.4g}",
        }
    name = p.contacts[index].name
    entry = {"constraint": "limits.normal_force", "kind": kind, "contact": name, "violation": v, "unit": "N"}
    if kind == "normal_force_min" and p.f_min == 0.0:
        entry["message"] = f"contact {name} would have to pull with {v:.4g} N"
    elif kind == "normal_force_min":
        entry["message"] = f"contact {name} reaches only {p.f_min - v:.4g} N of the minimum {p.f_min:.4g} N"
    else:
        f_max = p.f_max or 0.0  # this limit exists only when f_max is given
        entry["message"] = f"contact {name} would need {f_max + v:.4g} N, above the maximum {f_max:.4g} N"
    return entry


def diagnose(p: GraspProblem, joint_names: list[str]) -> tuple[Slack, list[dict[str, Any]]]:
    """The least widening of the limits that makes ``p`` feasible, and a report of it."""
    prog = violation_program(p)
    sol = solve_program(prog)
    if sol.y is None:
        raise SolverError(f"the violation program did not solve ({sol.raw_status})")
    v = np.maximum(sol.y[p.width :], 0.0)  # the program reports all its variables
    widen = v + 1e-7 * (1.0 + v)  # a hair more, so that the widened problem is strictly feasible
    lower, upper = np.zeros(len(p.contacts)), np.zeros(len(p.contacts))
    torque = np.zeros(len(p.torque_bound) if p.torque_bound is not None else 0)
    margin = 0.0
    report = []
    for (kind, index), vk, wk in zip(prog.slack_labels, v, widen, strict=True):
        if kind == "normal_force_min":
            lower[index] = wk
        elif kind == "normal_force_max":
            upper[index] = wk
        elif kind == "margin":
            margin = wk
        else:
            torque[index] += wk
        if vk > TOLERANCE:
            report.append(_entry(p, kind, index, float(vk), joint_names))
    return Slack(lower, upper, torque, margin), report


def equilibrium_entry(unbalanced: np.ndarray) -> dict[str, Any]:
    """The report of a load with a component outside range(G) [N, N·m]."""
    return {
        "constraint": "load",
        "kind": "equilibrium",
        "violation": float(np.linalg.norm(unbalanced)),
        "unit": "N, N·m",
        "message": f"the load has a component no contact can balance {np.round(unbalanced, 6).tolist()} [N, N·m]",
    }
