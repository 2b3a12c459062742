"""Per-contact forces and friction margins of a contact-force vector ``t`` (docs/results.md, margins).

Computed from ``t`` alone, independently of how it was optimised, so that a
reported margin always recomputes from the reported forces.

Round-off: a reported number within ``ROUND_OFF`` of the result's largest force
(moments compared through the length scale ``L``) is reported as 0, since the
solver finds the forces to about that relative accuracy; so a contact at the
edge of its cone shows ``f_n = 0``, not ``−8e-09 N``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels.readout import tie_cut
from ..kinematics.matrices import GraspMatrices
from ..linalg import Array, chop

#: Relative accuracy of a solved ``t``: an interior-point answer ends a little inside the bounds it
#: meets (seen: f_n = 1.9e-7 N beside 9 N forces in paper-4.2, for a bound f_n ≥ 0).
ROUND_OFF = 1e-7

#: Margins within this of the smallest (relative, and absolute in N) tie: each is named, in input order.
TIE_TOLERANCE = 1e-6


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


def contact_forces(m: GraspMatrices, t: Array, tol: float = 0.0) -> ContactForces:
    """Each contact's forces and margin; values within ``tol`` [N] (``tol · L`` for
    moments [N·m]) of zero are reported as 0."""
    wrench = (m.wrench_map @ t).reshape(-1, 6)
    force, moment = wrench[:, :3], wrench[:, 3:]
    # row-wise dot products and norms written out: einsum and norm cost more at this size
    fn = (force * m.normals).sum(axis=1)
    tangential = force - fn[:, None] * m.normals
    ft = np.sqrt((tangential * tangential).sum(axis=1))
    mn = (moment * m.normals).sum(axis=1)
    # force and moment are copies (or exact multiples) of entries of t: as clean as t is
    return ContactForces(force, moment, *scalars(m, fn, ft, mn, tol))


def scalars(m: GraspMatrices, fn: Array, ft: Array, mn: Array, tol: float) -> Array:
    """``(f_n, f_t, m_n, margin)`` (4, n): the margin of each contact from its normal force,
    tangential force and normal moment, and all four with values within ``tol`` [N] of 0
    (``tol · L`` for moments) reported as 0."""
    cone = m.friction * fn - np.hypot(ft, m.torsion * mn)  # hard fingers have torsion 0
    margin = np.where(m.friction > 0.0, cone, fn)
    margin[m.bonded] = np.nan
    return chop(np.array([fn, ft, mn, margin]), tol * m.scalar_units)


def grasp_margin(names: list[str], margins: list[float | None]) -> tuple[float | None, list[str]]:
    """The smallest margin and every name that has it, in input order (None, [] when none has one).

    Tie rule: margins within ``TIE_TOLERANCE`` (relative, and absolute in N) of the
    smallest count as equal, and each such name is given.
    """
    given = [v for v in margins if v is not None]
    if not given:
        return None, []
    smallest = min(given)
    if smallest != smallest:
        raise ValueError(f"no smallest margin among {margins!r} (a NaN?)")
    cut = tie_cut(smallest, TIE_TOLERANCE)
    return smallest, [name for name, v in zip(names, margins, strict=True) if v is not None and v <= cut]
