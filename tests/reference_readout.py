"""The read-out's quantities one by one from their definitions, in numpy: the tests' oracle for
solver/kernels/reader.pyx (which computes them all in two stacked products, solver/results/readout.py).

``contact_forces``: each contact's wrench, normal and tangential force, normal moment and margin
of a force vector ``t``; ``displacements``: ``(Δq, Δu)`` of an active change ``y0 → y``, each with
the round-off rule the results state (docs/results.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from graspopt.solver.kinematics.matrices import GraspMatrices
from graspopt.solver.linalg import Array, chop, largest
from graspopt.solver.results.margins import ROUND_OFF
from graspopt.solver.results.readout import moves_of
from graspopt.solver.subspaces.decomposition import Decomposition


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


def y_round_off(y_and_y0: Array) -> float:
    """The solver's accuracy on ``y``: ``ROUND_OFF`` of the larger of ``|y|``, ``|y0|`` (given stacked)."""
    return ROUND_OFF * largest(np.abs(y_and_y0))


def displacements(d: Decomposition, y: Array, y0: Array) -> tuple[Array, Array]:
    """``(Δq, Δu)`` of an active change from ``y0`` to ``y`` [rad or m, (m, rad)], as a result reports
    them: what round-off of ``y`` can move (:func:`y_round_off` through each row's gain) set to 0.
    A ``y`` longer than ``y0`` ends in the fiber's coordinates ``z``."""
    r = len(y) - len(y0)
    moves, gain = moves_of(d, r)
    y0 = np.concatenate([y0, np.zeros(r)]) if r else y0
    dx = moves @ (y - y0)
    dx = np.where(np.abs(dx) <= y_round_off(np.concatenate([y, y0])) * gain, 0.0, dx)
    return dx[:-6], dx[-6:]
