"""Per-contact forces and friction margins of a contact-force vector ``t`` (DESIGN.md §6.3).

Computed from ``t`` alone, independently of how it was optimised, so that a
reported margin always recomputes from the reported forces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .linalg import Array
from .matrices import GraspMatrices
from .spec import GraspSpec


@dataclass(frozen=True)
class ContactForce:
    """One contact's share of ``t``, in the world frame.

    ``margin`` [N] is ``μ f_n − ‖f_t‖`` (hard finger), ``μ f_n − ‖(f_t, (μ/γ) m_n)‖``
    (soft finger), ``f_n`` (frictionless), None (complete: bonded, no friction limit).
    """

    name: str
    force: Array  # (3,) [N]
    moment: Array  # (3,) [N·m]
    normal_force: float
    tangential_force: float
    normal_moment: float
    margin: float | None


def contact_forces(spec: GraspSpec, m: GraspMatrices, t: Array) -> list[ContactForce]:
    out = []
    for i, c in enumerate(spec.contacts):
        tb, n = t[m.blocks[i]], m.normals[i]
        force = tb[0] * n if c.model == "frictionless" else tb[:3]
        if c.model == "soft_finger":
            moment = tb[3] * n
        elif c.model == "complete":
            moment = tb[3:6]
        else:
            moment = np.zeros(3)
        fn = float(n @ force)
        tangential = force - fn * n
        ft = math.sqrt(float(tangential @ tangential))
        mn = float(n @ moment)
        margin: float | None
        if c.model == "frictionless":
            margin = fn
        elif c.model == "hard_finger":
            margin = c.friction * fn - ft  # type: ignore[operator]
        elif c.model == "soft_finger":
            k = c.friction / c.torsional_friction  # type: ignore[operator]
            margin = c.friction * fn - math.hypot(ft, k * mn)  # type: ignore[operator]
        else:
            margin = None
        out.append(ContactForce(c.name, force, moment, fn, ft, mn, margin))
    return out


def grasp_margin(contacts: list[ContactForce]) -> tuple[float | None, str | None]:
    """The smallest margin and the contact that has it (None when no contact has a margin)."""
    with_margin = [c for c in contacts if c.margin is not None]
    if not with_margin:
        return None, None
    worst = min(with_margin, key=lambda c: c.margin)  # type: ignore[arg-type, return-value]
    return worst.margin, worst.name
