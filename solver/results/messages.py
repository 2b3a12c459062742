"""The one sentence of a result: what happened, in words a planner can act on.

Every status has its own sentence (``optimal`` that holds or slips, no margin
at all, ``infeasible``, ``unbounded``, ``unbalanced``, ``solver_error``); the
sentences for blocking limits are the diagnosis's (:mod:`solver.optimisation.diagnosis`).
When the answer leaves the small-displacement model, the message says so first.
"""

from __future__ import annotations

from typing import Any

from ..model.words import listed


def message(status: str, holds: bool, margin: float | None, weakest: list[str], report: list[dict[str, Any]]) -> str:
    """The sentence of a status (``weakest``: the contacts with the smallest margin, every one of a
    tie; ``report``: the diagnosis's entries)."""
    if status == "unbalanced":
        return report[0]["message"]
    if status == "infeasible":
        return "the hard limits cannot all hold: " + "; ".join(r["message"] for r in report)
    if status == "unbounded":
        return "the objective is unbounded: bound limits.normal_force from above, or the joint torques"
    if status == "solver_error":
        return "the solver failed; the forces shown are the current ones"
    if margin is None:
        return "no contact has a friction limit (all are complete contacts)"
    if holds:
        return f"the grasp holds: worst margin {margin:.4g} N, at {listed(weakest)}"
    verb = "slips" if len(weakest) == 1 else "slip"
    return f"the grasp slips: {listed(weakest)} {verb} first (margin {margin:.4g} N)"


def unbounded_margin(squeeze: float, required: float) -> str:
    """The sentence of a max_margin whose margin grows without bound, shown by its least squeeze."""
    return (
        "the grasp holds: its margin grows without bound as the hand squeezes harder (nothing caps the normal "
        f"forces). Shown: the least squeeze that holds it, Σ f_n = {squeeze:.4g} N with every margin ≥ "
        f"{required:.4g} N; bound limits.normal_force from above for the largest margin within a cap"
    )


def _beyond(validity: dict[str, Any], rotation: str, translation: str) -> bool:
    th = validity["thresholds"]
    return (validity[rotation] or 0.0) > th["rotation"] or (validity[translation] or 0.0) > th["translation"]


def outside_linear_model(
    validity: dict[str, Any], joints_bounded: bool, set_points_small: bool, object_bounded: bool
) -> str:
    """The prefix of a message whose answer leaves the small-displacement model, with the fix that
    applies: a bound to set, or, where it is set and met, what moves beyond it (``set_points_small``:
    every set-point change is within its threshold)."""
    fixes = []
    if _beyond(validity, "max_joint_displacement", "max_prismatic_displacement"):
        if not joints_bounded:
            fixes.append("bound limits.joint_displacement")
        elif set_points_small and validity["joints_judged"] == "motion":
            fixes.append(
                "the set-points meet limits.joint_displacement, but the joints move further as their servos "
                "give under the torques J^T Δt: lower it, or bound limits.joint_torque or limits.normal_force"
            )
        else:
            fixes.append("lower limits.joint_displacement to the threshold")
    if _beyond(validity, "max_object_rotation", "max_object_translation"):
        fixes.append("lower limits.object_displacement" if object_bounded else "bound limits.object_displacement")
    return f"outside the linear model: {'; '.join(validity['warnings'])} ({'; or '.join(fixes)}). Within the model: "


def check_the_spec(checks: tuple[dict[str, Any], ...]) -> str:
    """The prefix of a message whose spec fails a physical check (solver/kinematics/plausibility.py)."""
    return f"check the spec ({listed([c['field'] for c in checks])}; see checks). Computed as given: "
