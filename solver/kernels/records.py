"""The named records the parametric-program kernel takes and returns (solver/kernels/parametric.pyx).

Arrays are C-contiguous float64 (codes and row starts: C ints), sized by the grasp's contacts
``k``, components ``l``, joints ``q`` and the basis's ``e`` columns.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]  # as solver/linalg.py's: the kernels import nothing of the package


class ContactRows(NamedTuple):
    """What the friction and normal-force rows are written from, per contact."""

    wrench_map: Array  # (6k, l): each contact's wrench from t
    tangents: Array  # (k, 2, 3)
    normals: Array  # (k, 3)
    models: NDArray[np.intc]  # (k,): the CONTACT_MODELS codes
    starts: NDArray[np.intc]  # (k,): each contact's first row of t
    friction: Array  # (k,): μ, 0 where it bounds nothing
    torsion: Array  # (k,): μ/γ on a soft finger's normal moment, else 0 [1/m]


class Objective(NamedTuple):
    code: int  # OBJECTIVE_CODE in solver/optimisation/assembly.py
    margin: float  # the margin every contact keeps, where the objective has one [N]


class Limits(NamedTuple):
    """The boxes; a side that is NaN (or a bound that is None) has no row."""

    f_min: float  # [N]
    f_max: float  # [N], NaN: none
    torque: Array | None  # (q,) [N·m or N]
    displacement: Array | None  # (q,) on the set-points [rad or m]
    positions: tuple[Array, Array] | None  # (lower, upper) relative to the current position (q,) each
    translation: float  # the object's, [m], NaN: none
    rotation: float  # the object's, [rad], NaN: none


class ProgramRows(NamedTuple):
    """The program ``(P, q0, A, b0, cones)`` at θ = 0 and its parameter columns (see
    solver/optimisation/program.py, ParametricProgram)."""

    P: Array | None
    q0: Array
    A: Array
    b0: Array
    cones: list[tuple[str, int]]
    margin_index: int | None  # the variable s of a maximised margin
    A_theta: Array
    P_theta: Array
    q_theta: Array
    P_theta_theta: Array
