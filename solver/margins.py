"""Per-contact forces and friction margins of a contact-force vector ``t`` (DESIGN.md §6.3).

Computed from ``t`` alone, independently of how it was optimised, so that a
reported margin always recomputes from the reported forces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .linalg import Array
from .matrices import GraspMatrices


@dataclass(frozen=True)
class ContactForces:
    """Every contact's share of ``t``, in the world frame (arrays over contacts).

    ``margin`` [N] is ``μ f_n − ‖f_t‖`` (hard finger), ``μ f_n − ‖(f_t, (μ/γ) m_n)‖``
    (soft finger), ``f_n`` (frictionless), NaN (complete: bonded, no friction limit).
    """

    force: Array  # (n, 3) [N]
    moment: Array  # (n, 3) [N·m]
    normal_force: Array  # (n,) [N]
    tangential_force: Array  # (n,) [N]
    normal_moment: Array  # (n,) [N·m]
    margin: Array  # (n,) [N]


def contact_forces(m: GraspMatrices, t: Array) -> ContactForces:
    wrench = (m.wrench_map @ t).reshape(-1, 6)
    force, moment = wrench[:, :3], wrench[:, 3:]
    # row-wise dot products and norms written out: einsum and norm cost more at this size
    fn = (force * m.normals).sum(axis=1)
    tangential = force - fn[:, None] * m.normals
    ft = np.sqrt((tangential * tangential).sum(axis=1))
    mn = (moment * m.normals).sum(axis=1)
    cone = m.friction * fn - np.hypot(ft, m.torsion * mn)  # hard fingers have torsion 0
    margin = np.where(m.friction > 0.0, cone, fn)
    margin[m.bonded] = np.nan
    return ContactForces(force, moment, fn, ft, mn, margin)


def grasp_margin(names: list[str], c: ContactForces) -> tuple[float | None, str | None]:
    """The smallest margin and the contact that has it (None when no contact has a margin)."""
    margins = np.where(np.isnan(c.margin), np.inf, c.margin)
    i = int(np.argmin(margins))
    if margins[i] == np.inf:
        return None, None
    return float(margins[i]), names[i]
