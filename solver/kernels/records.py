"""The named records the kernels take and return (solver/kernels/parametric.pyx and reader.pyx).

Arrays are C-contiguous float64 (codes and row starts: C ints), sized by the grasp's contacts
``k``, components ``l``, joints ``q`` and the basis's ``e`` columns.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]  # as solver/linalg.py's: the kernels import nothing of the package


class Transmits(NamedTuple):
    """Per contact (k,), what its model transmits, read off the one table of the models
    (CONTACT_MODELS in solver/model/schema.py): the kernels know no model by name or number."""

    forces: NDArray[np.intc]  # 1: the force along the normal; 3: the whole force
    moments: NDArray[np.intc]  # 0: none; 1: the moment about the normal; 3: the whole moment
    friction: NDArray[np.uint8]  # 1: μ bounds it, its margin is a friction cone's
    torsion: NDArray[np.uint8]  # 1: its cone bounds the moment about the normal too (μ/γ)
    bonded: NDArray[np.uint8]  # 1: no margin and no normal-force bound (it may pull)


class ContactRows(NamedTuple):
    """What the friction and normal-force rows are written from, per contact."""

    wrench_map: Array  # (6k, l): each contact's wrench from t
    tangents: Array  # (k, 2, 3)
    normals: Array  # (k, 3)
    transmits: Transmits
    starts: NDArray[np.intc]  # (k,): each contact's first row of t
    friction: Array  # (k,): μ, 0 where it bounds nothing
    torsion: Array  # (k,): μ/γ on a soft finger's normal moment, else 0 [1/m]


class ObjectiveRows(NamedTuple):
    """The objective as the program's rows state it."""

    code: int  # OBJECTIVE_CODE in solver/optimisation/assembly.py
    margin: float  # the margin every contact keeps, where the objective has one [N]
    moving: int  # min_change: how many of the basis's first coordinates y − y0 counts


class LimitRows(NamedTuple):
    """The boxes; a side that is NaN (or a bound that is None) has no row."""

    f_min: float  # [N]
    f_max: float  # [N], NaN: none
    torque: Array | None  # (q,) [N·m or N]
    displacement: Array | None  # (q,) on the set-points [rad or m]
    positions: tuple[Array, Array] | None  # (lower, upper) relative to the current position (q,) each
    translation: float  # the object's, [m], NaN: none
    rotation: float  # the object's, [rad], NaN: none


#: What a program's row limits, as solver/kernels/parametric.pyx codes it: a contact's margin and
#: normal force, then each box kind's upper and lower sides, in the order the problem lists the
#: boxes (solver/optimisation/problem.py ``Box.kind``).
ROW_KINDS = (
    "margin",
    "normal_force_min",
    "normal_force_max",
    "joint_torque_max",
    "joint_torque_min",
    "joint_displacement_max",
    "joint_displacement_min",
    "joint_position_max",
    "joint_position_min",
    "object_translation_max",
    "object_translation_min",
    "object_rotation_max",
    "object_rotation_min",
)


class ProgramRows(NamedTuple):
    """The program ``(P, q0, A, b0, cones)`` at θ = 0 and its parameter columns (see
    solver/optimisation/cone.py, ParametricProgram)."""

    P: Array | None
    q0: Array
    A: Array
    b0: Array
    cones: list[tuple[str, int]]
    labels: NDArray[np.intc]  # (rows, 3): what each row limits, (ROW_KINDS index, contact or box, row)
    margin_index: int | None  # the variable s of a maximised margin
    A_theta: Array
    P_theta: Array
    q_theta: Array
    P_theta_theta: Array


class ReadoutMaps(NamedTuple):
    """The read-out's stacked maps (reader.pyx ``maps``; solver/results/readout.py says what each
    row is): ``first`` of ``z = (y, y0, t0, w, u)``, per row the units of the parts and their
    inverses and how far round-off of ``y`` and of ``u`` moves it, and ``second`` of ``t``."""

    first: Array
    inverse_units: Array
    part_units: Array
    y_gains: Array
    u_gains: Array
    second: Array


class ReadGains(NamedTuple):
    """Per contact: μ (1 on a frictionless contact, whose margin is f_n), the cone term's gain (0
    there), 1 on a bonded one (no margin); per joint: how far round-off of t moves its torque
    [m or 1], 1 on a prismatic one."""

    normal: Array
    cone: Array
    bonded: NDArray[np.uint8]
    torque: Array
    prismatic: NDArray[np.uint8]


class Largest(NamedTuple):
    """The largest displacements of a solution, each with where it is (-1: nowhere), for the
    validity block (solver/results/validity.py): the first of equals."""

    revolute: float  # the motion of a revolute joint (its set-point's when the servo is unknown) [rad]
    revolute_at: int  # its joint's index
    prismatic: float  # |Δq| of a prismatic joint [m]
    prismatic_at: int
    rotation: float  # |Δφ| of the object, the whole displacement [rad]
    rotation_axis: int  # 0, 1, 2: x, y, z
    translation: float  # |Δr| of the object [m]
    translation_axis: int


class Reading(NamedTuple):
    """One solution's reported numbers, JSON-ready, round-off set to 0 [N, N·m, rad, m].

    ``contacts``: per contact, ``name``, ``force``, ``moment``, ``normal_force``,
    ``tangential_force``, ``normal_moment`` and ``margin`` (None on a complete contact).
    A named tuple, not a frozen dataclass: it is made on every solve, and a tuple is made faster."""

    t: list[float]
    load: list[float]
    active: list[float]
    preload: list[float]
    joint_displacement: list[float] | None  # Δq, the set-points' change [rad or m]
    object_displacement: list[float] | None  # Δu from the reference state [m, rad]
    object_load: list[float] | None  # its part under the load change, set-points held
    object_active: list[float] | None  # its part from Δq
    joint_motion: list[float] | None  # Δq − C_q J^T Δt; None where C_q is not known
    contacts: list[dict[str, Any]]
    torques: list[float]
    margin: float | None  # the smallest, None when no contact has one [N]
    weakest: list[
        str
    ]  # the contacts that have it, in input order (the tie rule of solver/results/margins.py grasp_margin)
    largest: Largest | None  # None without (Δq, Δu)
