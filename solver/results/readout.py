"""Every number a solve reports, read off its solution in two matrix products.

A result reports ``t`` and its parts, each contact's wrench, normal and
tangential force, normal moment and margin, the joint torques and ``(Δq, Δu)``
(docs/results.md). All but the norms and margins are linear in the solution,
so a :class:`Readout` stacks their maps once per compiled grasp:

* the first product maps ``z = (y, y0, t0, w)`` to ``t``, the load, active and
  preload parts, and ``(Δq, Δu) = M (y − y0)``;
* round-off is then set to 0 (``margins.ROUND_OFF`` of the largest force, as
  :func:`solver.results.margins.contact_forces` does), and the second product maps the
  clean ``t`` to the contacts' wrenches, normal forces, tangential force vectors,
  normal moments and the joint torques ``J^T t``.

Computed one numpy call at a time, the same numbers cost about sixty calls
(~1 µs each at this size) per solve; a control loop pays that on every call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg import Array, largest
from ..subspaces.decomposition import Decomposition
from .margins import ROUND_OFF, ContactForces, scalars


@dataclass(frozen=True)
class Reading:
    """One solution's reported numbers (round-off set to 0): arrays [N, N·m, rad, m]."""

    t: Array
    load: Array
    active: Array
    preload: Array
    forces: ContactForces
    torques: Array
    joint_displacement: Array | None
    object_displacement: Array | None


@dataclass(frozen=True)
class Readout:
    """The two stacked maps of one compiled grasp (see the module docstring)."""

    first: Array  # (4l [+ q + 6], 2b + l + 6), b the basis's columns
    first_units: Array  # (4l,): 1 on forces, L on moments
    moves_gain: Array | None  # (q + 6,): how far round-off of y moves each displacement
    second: Array  # (6k + k + 3k + k + q, l)
    d: Decomposition

    def read(self, y: Array, y0: Array, t0: Array, w: Array) -> Reading:
        """The reported numbers of the solution ``y`` at ``(y0, t0)`` under the load ``w``."""
        m = self.d.matrices
        l, k, q = len(t0), len(m.models), len(m.torque_gain)
        v = self.first @ np.concatenate([y, y0, t0, w])
        parts = v[: 4 * l]
        size = np.abs(parts) / self.first_units
        eps = ROUND_OFF * largest(size)
        t, load, active, preload = np.where(size <= eps, 0.0, parts).reshape(4, l)
        dq = du = None
        if self.moves_gain is not None:
            dq, du = clean_moves(v[4 * l :], y, y0, self.moves_gain)
        u = self.second @ t
        wrench = u[: 6 * k].reshape(k, 6)
        fn, mn = u[6 * k : 7 * k], u[10 * k : 11 * k]
        tangential = u[7 * k : 10 * k].reshape(k, 3)
        ft = np.sqrt((tangential * tangential).sum(axis=1))
        fn, ft, mn, margin = scalars(m, fn, ft, mn, eps)
        tau = u[11 * k : 11 * k + q]
        tau = np.where(np.abs(tau) <= eps * m.torque_gain, 0.0, tau)
        forces = ContactForces(wrench[:, :3], wrench[:, 3:], fn, ft, mn, margin)
        return Reading(t, load, active, preload, forces, tau, dq, du)


def readout(d: Decomposition, basis: Array, active: bool) -> Readout:
    """The maps for a solve over ``basis`` (``E``, or ``A`` for every internal force);
    ``active``: report ``(Δq, Δu)`` (only the active subspace has them)."""
    m = d.matrices
    l, b = basis.shape
    k = len(m.models)
    gain = d.displacement_map[1] if active else None
    # columns: y (b), y0 (b), t0 (l), w (6); rows: t, load, active, preload (l each) [, Δq and Δu]
    first = np.zeros((4 * l + (len(gain) if gain is not None else 0), 2 * b + l + 6))
    diagonal = np.arange(l)
    first[:l, :b] = basis  # t = t0 + B y
    first[diagonal, 2 * b + diagonal] = 1.0
    first[l : 2 * l, 2 * b + l :] = -d.GK_pinv  # load = −G_K^+ w
    first[2 * l : 3 * l, :b] = basis  # active = B y
    first[3 * l + diagonal, 2 * b + diagonal] = 1.0  # preload = t0 − load
    first[3 * l : 4 * l, 2 * b + l :] = d.GK_pinv
    if active:
        moves = d.displacement_map[0]  # (Δq, Δu) = M (y − y0)
        first[4 * l :, :b], first[4 * l :, b : 2 * b] = moves, -moves
    # per contact: n^T, I − n n^T on its force; n^T on its moment (its rows of the wrench map)
    n = m.normals
    wrench = m.wrench_map.reshape(k, 6, l)
    normal = (n[:, None, :] @ wrench[:, :3])[:, 0]  # (k, l)
    tangential = (np.eye(3) - n[:, :, None] * n[:, None, :]) @ wrench[:, :3]  # (k, 3, l)
    twist = (n[:, None, :] @ wrench[:, 3:])[:, 0]
    second = np.vstack([m.wrench_map, normal, tangential.reshape(3 * k, l), twist, m.J.T])
    return Readout(first, np.tile(m.unit_scale, 4), gain, second, d)


def clean_moves(moves: Array, y: Array, y0: Array, gain: Array) -> tuple[Array, Array]:
    """``(Δq, Δu)`` from the stacked ``moves = M (y − y0)``, with what round-off of ``y`` (the solver's
    accuracy, ``ROUND_OFF`` of the larger of ``|y|``, ``|y0|``, through each row's ``gain``) can
    move set to 0."""
    eps = ROUND_OFF * max(largest(np.abs(y)), largest(np.abs(y0)))
    moves = np.where(np.abs(moves) <= eps * gain, 0.0, moves)
    return moves[:-6], moves[-6:]


def displacements(d: Decomposition, y: Array, y0: Array) -> tuple[Array, Array]:
    """``(Δq, Δu)`` of an active change from ``y0`` to ``y`` [rad or m, (m, rad)], as a result reports them."""
    moves, gain = d.displacement_map
    return clean_moves(moves @ (y - y0), y, y0, gain)
