"""Every number a solve reports, read off its solution in two matrix products.

A result reports ``t`` and its parts, each contact's wrench, normal and
tangential force, normal moment and margin, the joint torques and ``(Δq, Δu)``
(docs/results.md). All but the norms and margins are linear in the solution,
so a :class:`Readout` stacks their maps once per compiled grasp:

* the first product maps ``z = (y, y0, t0, w, u)`` to ``t``, the load, active and
  preload parts, and the displacements (:func:`moving_rows`): the set-points' ``Δq``, the
  object's whole ``Δu`` from the reference state and its load part ``u`` and active part,
  and the joints' actual motion; round-off is then set to 0 in one pass: on the parts,
  ``margins.ROUND_OFF`` of the largest force, on the displacements what round-off of ``y``
  and ``u`` moves them (``ROUND_OFF`` of the largest of ``|y|``, ``|y0|``, ``|u|`` through
  each row's gains);
* the second product maps the clean ``t`` to, per contact, its wrench, normal
  force, normal moment and the vector ``(f_t, (μ/γ) m_n)`` whose norms give
  ``‖f_t‖`` and the margin's cone term, then the joint torques ``J^T t``; from these, the
  smallest margin and its contact, and the largest displacements the validity block reports.

The maps are stacked, and the arithmetic of both products, the cuts and the writing of the
result's lists and per-contact dicts run, in compiled calls (solver/kernels/reader.pyx): a
control loop pays the second on every solve, and computed one quantity at a time in numpy the
same numbers take about sixty calls. The reader is the one production path of these numbers:
``Reader.contacts`` gives the contact table of any ``t`` (design's preload) and
``Reader.joint_displacement`` the ``Δq`` of any change of ``y`` (evaluate's, at capacity);
tests/reference_readout.py defines each quantity one by one, as the tests' oracle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import reader as kernel
from ..kernels.records import ReadGains, Reading
from ..linalg import Array
from ..subspaces.decomposition import Decomposition
from .margins import ROUND_OFF, TIE_TOLERANCE


@dataclass(frozen=True)
class Readout:
    """One compiled grasp's read-out: the compiled reader of its stacked maps (see the module
    docstring), their shapes checked once."""

    reader: kernel.Reader
    nbytes: int  # the maps' [bytes], for the cache's budget

    def read(self, y: Array, y0: Array, t0: Array, w: Array, u: Array) -> Reading:
        """The reported numbers of the solution ``y`` at ``(y0, t0)`` under the load ``w``, whose
        object displacement with the set-points held is ``u`` (``Decomposition.load_displacement``)."""
        return self.reader.read(y, y0, t0, w, u)

    def read_arrays(
        self, y: Array, y0: Array, t0: Array, w: Array, u: Array
    ) -> tuple[Array, Array | None, float | None]:
        """:meth:`read`'s ``t`` (l), ``Δq`` (q; None without moves) and margin (None: no contact has
        one), the same numbers, with none of the result's lists and dicts (a control loop's)."""
        return self.reader.read_arrays(y, y0, t0, w, u)


def readout(d: Decomposition, basis: Array, active: bool, names: list[str], fiber: int = 0) -> Readout:
    """The read-out of a solve over ``basis`` (``E``, or ``A`` for every internal force);
    ``active``: report the displacements (only the active subspace has them); ``names``: the
    contacts'; ``fiber``: the solution also has the fiber's ``r`` coordinates ``z`` after ``y``
    (and ``y0`` is read with ``r`` zeros after it).

    The maps: ``first`` (4l [+ 2q + 18 or q + 18], 2b + l + 12) of ``z = (y, y0, t0, w, u)``; per
    row, the units of the parts (1 on forces, L on moments, 0 on the moves), their inverses, and
    how far round-off of ``y`` and of ``u`` moves each displacement; ``second`` (12 k + q, l): per
    contact force (3), moment (3), f_n, m_n, f_t (3), (μ/γ) m_n, then J^T. Per contact: μ (1 on a
    frictionless contact, whose margin is f_n), the cone term's gain (0 there), and 1 on a bonded
    one (no margin); per joint, how far round-off of t moves its torque [m or 1]."""
    m = d.matrices
    if fiber:  # the solution is (y, z): z moves no force
        basis = np.hstack([basis, np.zeros((basis.shape[0], fiber))])
    moving_y, moving_u = moving_rows(d, basis, fiber) if active else (None, None)
    maps = kernel.maps(
        np.ascontiguousarray(basis), d.GK_pinv, moving_y, moving_u, m.unit_scale, m.normals, m.wrench_map,
        m.torsion, m.J, m.length_scale,
    )  # fmt: skip
    frictional = m.friction > 0.0
    normal_gains, cone_gains = np.where(frictional, m.friction, 1.0), frictional.astype(float)
    bonded, torque_gains = m.bonded.astype(np.uint8), np.ascontiguousarray(m.torque_gain)
    prismatic = m.prismatic.astype(np.uint8)
    gains = ReadGains(normal_gains, cone_gains, bonded, torque_gains, prismatic)
    sizes = (basis.shape[0], m.J.shape[1], basis.shape[1])
    reader = kernel.Reader(maps, gains, sizes, list(names), m.length_scale, ROUND_OFF, TIE_TOLERANCE)
    return Readout(reader, sum(a.nbytes for a in (*maps, *gains)))


def moving_rows(d: Decomposition, basis: Array, fiber: int = 0) -> tuple[Array, Array]:
    """``(Y, U)``: the displacements a result reports as ``Y (y − y0) + U u``, ``u`` the object's
    displacement under the load change with the set-points held (docs/method.md, what moves).

    Rows: the set-points' ``Δq`` (q); the object's whole ``Δu`` (6), its load part ``u`` (6) and
    its active part (6); then, where the servos' compliance ``C_q`` is known, the joints' motion
    ``Δq − C_q J^T Δt`` with ``Δt = B (y − y0) − K G^T u`` (q). ``basis`` (l, b) is the solve's,
    ``fiber`` columns of it ``z`` (zero columns)."""
    m = d.matrices
    moves = moves_of(d, fiber)[0]
    q = m.J.shape[1]
    M_q, M_u = moves[:q], moves[q:]
    eye, none = np.eye(6), np.zeros((6, basis.shape[1]))
    Y, U = [M_q, M_u, none, M_u], [np.zeros((q, 6)), eye, eye, np.zeros((6, 6))]
    if m.servo_compliance is not None:
        wind = m.servo_compliance[:, None] * m.J.T  # C_q J^T
        Y.append(M_q - wind @ basis)
        U.append(wind @ (m.K @ m.G.T))
    return np.ascontiguousarray(np.vstack(Y)), np.ascontiguousarray(np.vstack(U))


def moves_of(d: Decomposition, fiber: int = 0) -> tuple[Array, Array]:
    """``(M, g)``: ``(Δq, Δu) = M (y − y0)`` stacked, and its rows' gains (``displacement_map``);
    with ``fiber``, of ``(y, z)``: ``Δq = M_q (y − y0) + N z``, ``Δu = M_u (y − y0) + X z``."""
    return d.fiber_displacement_map if fiber else d.displacement_map
