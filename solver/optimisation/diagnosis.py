"""Why a grasp is infeasible: which hard limit blocks, and by how much.

The violation program (:func:`solver.optimisation.program.violation_program`, made from a
stated problem's rows) finds the
least total widening of the limits that admits a solution; each limit that
must widen is reported with its amount, and the widened problem is then
solved with the caller's objective to give the best reachable grasp.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.errors import SolverError
from ..model.words import unbalanced
from .backends.clarabel_ import solve_program
from .problem import GraspProblem, Slack
from .program import violation_program

#: Widenings below this [N or N·m] are round-off, not a blocking limit.
TOLERANCE = 1e-6


_XYZ_UNIT = {"object_translation": "m", "object_rotation": "rad"}


def _box_entry(p: GraspProblem, kind: str, b: int, j: int, v: float) -> dict[str, Any]:
    """The report of box ``b``'s row ``j`` that must widen by ``v`` on one side."""
    box = p.boxes[b]
    base, side = kind.rsplit("_", 1)  # e.g. joint_torque, max
    bound = box.upper[j] if side == "max" else box.lower[j]
    needed = bound + v if side == "max" else bound - v
    label = box.labels[j]
    if base in _XYZ_UNIT:
        unit = _XYZ_UNIT[base]
        verb = "move" if base == "object_translation" else "rotate"
        prep = "along" if base == "object_translation" else "about"
        message = (
            f"the object would have to {verb} {needed:.4g} {unit} {prep} {label}, "
            f"beyond the maximum ±{abs(bound):.4g} {unit}"
        )
        entry: dict[str, Any] = {"constraint": f"limits.object_displacement.{base.split('_')[1]}"}
    else:
        unit = {"joint_torque": ("N·m", "N")}.get(base, ("rad", "m"))[int(box.prismatic[j])]
        entry = {"constraint": f"limits.{base}[{j}]", "joint": label}
        if base == "joint_torque":
            message = f"joint {label} would need τ = {needed:+.4g} {unit}, beyond its bound ±{abs(bound):.4g} {unit}"
        elif base == "joint_displacement":
            message = (
                f"joint {label} would have to move {needed:+.4g} {unit}, beyond the maximum ±{abs(bound):.4g} {unit}"
            )
        else:
            q, edge = box.offset[j], "upper" if side == "max" else "lower"
            entry["constraint"] = "robot.joint_limits"
            message = (
                f"joint {label} would have to reach {q + needed:.4g} {unit} (Δq = {needed:+.4g} {unit}), "
                f"beyond its URDF {edge} limit {q + bound:.4g} {unit}"
            )
    return entry | {"kind": kind, "violation": v, "unit": unit, "message": message}


def _entry(p: GraspProblem, kind: str, index: int, row: int, v: float) -> dict[str, Any]:
    if kind == "margin":
        return {
            "constraint": "objective.margin",
            "kind": kind,
            "violation": v,
            "unit": "N",
            "message": f"the best reachable margin is {p.margin - v:.4g} N, below the required {p.margin:.4g} N",
        }
    if not kind.startswith("normal_force"):
        return _box_entry(p, kind, index, row, v)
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


def diagnose(p: GraspProblem) -> tuple[Slack, list[dict[str, Any]]]:
    """The least widening of the limits that makes ``p`` feasible, and a report of it."""
    prog = violation_program(p)
    sol = solve_program(prog)
    if sol.y is None:
        raise SolverError(f"the violation program did not solve ({sol.raw_status})")
    v = np.maximum(sol.y[p.width :], 0.0)  # the program reports all its variables
    widen = v + 1e-7 * (1.0 + v)  # a hair more, so that the widened problem is strictly feasible
    lower, upper = np.zeros(len(p.contacts)), np.zeros(len(p.contacts))
    boxes = tuple((np.zeros(len(b.lower)), np.zeros(len(b.lower))) for b in p.boxes)
    margin = 0.0
    report = []
    for (kind, index, row), vk, wk in zip(prog.slack_labels, v, widen, strict=True):
        if kind == "normal_force_min":
            lower[index] = wk
        elif kind == "normal_force_max":
            upper[index] = wk
        elif kind == "margin":
            margin = wk
        else:
            boxes[index][int(kind.endswith("_max"))][row] = wk
        if vk > TOLERANCE:
            report.append(_entry(p, kind, index, row, float(vk)))
    return Slack(lower, upper, boxes, margin), report


def equilibrium_entry(unbalanced_load: np.ndarray, motions: np.ndarray) -> dict[str, Any]:
    """The report of a load with a component outside range(G) [N, N·m] (``motions``: the free twists)."""
    return {
        "constraint": "load",
        "kind": "equilibrium",
        "violation": float(np.linalg.norm(unbalanced_load)),
        "unit": "N, N·m",
        "message": unbalanced(unbalanced_load, motions),
    }


def _box_reached(p: GraspProblem, kind: str, b: int, j: int) -> dict[str, Any]:
    """The entry of box ``b``'s row ``j`` that a solution reaches (its bound holds with equality)."""
    box = p.boxes[b]
    base, side = kind.rsplit("_", 1)
    bound, label = (box.upper[j] if side == "max" else box.lower[j]), box.labels[j]
    if base in _XYZ_UNIT:
        what, prep = ("translation", "along") if base == "object_translation" else ("rotation", "about")
        return {
            "constraint": f"limits.object_displacement.{what}",
            "message": f"the object reaches its {what} bound ±{abs(bound):.4g} {_XYZ_UNIT[base]} {prep} {label}",
        }
    unit = {"joint_torque": ("N·m", "N")}.get(base, ("rad", "m"))[int(box.prismatic[j])]
    entry = {"constraint": f"limits.{base}[{j}]", "joint": label}
    if base == "joint_torque":
        return entry | {"message": f"joint {label} reaches its torque bound ±{abs(bound):.4g} {unit}"}
    if base == "joint_displacement":
        return entry | {"message": f"joint {label} reaches its displacement bound ±{abs(bound):.4g} {unit}"}
    edge = "upper" if side == "max" else "lower"
    limit = box.offset[j] + bound
    return entry | {
        "constraint": "robot.joint_limits",
        "message": f"joint {label} reaches its URDF {edge} limit {limit:.4g} {unit}",
    }


def reached(p: GraspProblem, label: tuple[str, int, int]) -> dict[str, Any]:
    """What stops a load from growing: the limit ``label`` of :attr:`ConeProgram.row_labels`
    that holds with equality, as ``{constraint, kind, contact or joint, message}``."""
    kind, index, row = label
    if kind not in ("margin", "normal_force_min", "normal_force_max"):
        return {"kind": kind} | _box_reached(p, kind, index, row)
    c = p.contacts[index]
    entry: dict[str, Any] = {"kind": kind, "contact": c.name}
    if kind == "margin":
        entry["constraint"] = "contacts.friction" if c.model != "frictionless" else "contacts.model"
        if c.model == "frictionless":
            entry["message"] = f"contact {c.name} would pull"
        elif p.margin > 0:
            entry["message"] = f"contact {c.name} reaches the required margin {p.margin:.4g} N"
        else:
            entry["message"] = f"contact {c.name} slips"
        return entry
    entry["constraint"] = "limits.normal_force"
    if kind == "normal_force_min" and p.f_min == 0.0:
        entry["message"] = f"contact {c.name} would pull"
    elif kind == "normal_force_min":
        entry["message"] = f"contact {c.name} falls to its minimum normal force {p.f_min:.4g} N"
    else:
        entry["message"] = f"contact {c.name} reaches its maximum normal force {p.f_max or 0.0:.4g} N"
    return entry
