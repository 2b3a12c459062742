"""The force-optimisation problem over the active coordinates ``y`` (docs/method.md, the optimisation).

    t(y) = t0 + E y,   t0 = −G_K^+ w + P s0

Every quantity a constraint or objective needs is an affine function of ``y``. This module
states what the problem is: its variables, contacts, limits and objective, by name and in
numbers, which the diagnosis reports in words, and the parameters ``θ`` of a call. The program
every backend solves is one statement of it, the rows :mod:`solver.optimisation.assembly` writes
from the grasp's matrices; the affine terms themselves, the mathematics as it reads, are stated
in :mod:`solver.optimisation.statement` for the cvxpy backend and the tests alone.

Objectives (``kind``)
---------------------
``max_margin``  maximise ``s`` with ``margin_i(t) ≥ s`` for every contact with a
                margin (§6.3): the robust grasp.
``min_force``   minimise ``Σ_i f_n,i`` (``norm = normal_sum``) or ``‖t‖²``
                (``squared``) with every margin ``≥ m``.
``min_effort``  minimise ``‖J^T t‖²`` (joint torques) with every margin ``≥ m``.
``min_change``  minimise ``‖y − y0‖²`` with every margin ``≥ m``: the smallest
                correction of the current grasp.

``m`` is ``objective.margin`` (0 when not given). Hard limits: ``f_min ≤ f_n ≤
f_max`` (a ``complete`` contact is bonded and may pull: only ``f_max`` applies
to it), and boxes ``lower ≤ f(y) ≤ upper`` on affine functions of ``y``
(:class:`Box`): joint torques ``|τ_j| ≤ τ_max,j``, and, since ``Δq = M_q (y − y0)``
and ``Δu = u_w + M_u (y − y0)`` are linear too (docs/results.md, validity), joint
displacements ``|Δq_j| ≤ d_j``, the URDF's position limits ``q_min − q ≤ Δq ≤ q_max − q``
and object displacements ``|Δr_k| ≤ a``, ``|Δφ_k| ≤ b``. ``Δq`` is the change of the
joints' set-points (what a driver clips); ``Δu`` the object's whole displacement from the
reference state, ``u_w = (G K G^T)^+ Δw`` the load change's part of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..kinematics.grasp import Grasp
from ..linalg import Array, Mask
from ..subspaces.decomposition import Decomposition
from .cone import ConeProgram


@dataclass(frozen=True)
class Contact:
    """A contact of the problem: its name and model."""

    name: str
    model: str

    @property
    def has_margin(self) -> bool:
        return self.model != "complete"


@dataclass(frozen=True)
class Box:
    """``lower ≤ f(y) ≤ upper`` on one kind of quantity, row by row (±inf: no bound on that side).

    ``labels`` name the rows (joint names, or ``x``, ``y``, ``z``); ``offset`` is added to ``f``
    when the diagnosis reports a value (the current joint position, for the URDF's position
    limits), zeros otherwise.
    """

    kind: str  # joint_torque, joint_displacement, joint_position, object_translation, object_rotation
    lower: Array  # (k,)
    upper: Array  # (k,)
    labels: tuple[str, ...]
    offset: Array  # (k,)
    prismatic: Mask  # (k,): the row is in m (or N) rather than rad (or N·m)


@dataclass(frozen=True)
class Slack:
    """Widening of the hard limits, found when they cannot all hold [N, N·m, rad, m]."""

    lower: Array  # per contact, on f_min
    upper: Array  # per contact, on f_max
    boxes: tuple[tuple[Array, Array], ...]  # per box: (on lower, on upper), row by row
    margin: float = 0.0  # on the required margin


@dataclass(frozen=True)
class GraspProblem:
    """The whole problem over ``y`` (see the module docstring), and its rows."""

    e: int  # the variables: y, and the fiber's z where a displacement is bounded
    contacts: tuple[Contact, ...]
    f_min: float
    f_max: float | None
    boxes: tuple[Box, ...]
    kind: str
    margin: float  # required margin m [N] (objectives other than max_margin)
    norm: str
    pyramid_facets: int | None  # None: exact cones
    slack: Slack | None = field(default=None)
    n_param: int = 0  # parametric form: the affine maps have n_param more columns, for (t0, y0, u_w)
    # its rows (assembly.stated; program.relaxed widens them): a problem changed otherwise keeps
    # the rows it was stated with, so state it again
    program: ConeProgram | None = field(default=None, repr=False)
    # the grasp (at this call), decomposition and subspace of a problem stated for one load
    # (assembly.stated): what a backend that writes the problem afresh reads (cvxpy's terms)
    source: tuple[Grasp, Decomposition, str] | None = field(default=None, repr=False, compare=False)

    @property
    def width(self) -> int:
        """Columns of every affine map: ``e``, plus ``l + e + 6`` in the parametric form."""
        return self.e + self.n_param

    @property
    def margin_contacts(self) -> tuple[Contact, ...]:
        return tuple(c for c in self.contacts if c.has_margin)

    @property
    def maximises_margin(self) -> bool:
        """``max_margin`` with at least one contact that has a margin."""
        return self.kind == "max_margin" and bool(self.margin_contacts)


def coordinates_of(d: Decomposition, forces: Array | Sequence[float] | None) -> tuple[Array, Array]:
    """``(y0, s0)`` of current forces ``t`` [N, N·m] (zeros for None)."""
    if forces is None:
        return np.zeros(d.e), np.zeros(d.p)
    t = np.asarray(forces, dtype=float)
    return d.active_coordinates(t), d.preload_coordinates(t)


def subspace_basis(d: Decomposition, subspace: str) -> Array:
    """``E`` for ``"active"``, ``A`` (all internal forces) for ``"internal"``, ``[E P]`` for
    ``"designable"`` (the active forces and the preload both chosen: one load of a preload design)."""
    if subspace == "designable":
        return np.hstack([d.E, d.P])
    return d.A if subspace == "internal" else d.E


def parameters_of(
    d: Decomposition, subspace: str, w: Array, forces: Array | Sequence[float] | None
) -> tuple[Array, Array]:
    """``(t0, y0)``: the fixed part ``−G_K^+ w + P s0`` [N, N·m] and the current ``y``, for a load
    ``w`` [N, N·m] and current forces (None: none)."""
    if subspace == "internal":
        return d.load_part(w), np.zeros(d.h)
    if subspace == "designable":  # no preload held (it is chosen); Δq from the current y0
        return d.load_part(w), np.concatenate([coordinates_of(d, forces)[0], np.zeros(d.p)])
    if forces is None:  # no preload to hold, nothing to add (+ 0.0 would only turn −0.0 into 0.0)
        return d.load_part(w), np.zeros(d.e)
    y0, s0 = coordinates_of(d, forces)
    return d.load_part(w) + d.P @ s0, y0


def load_displacement_of(d: Decomposition, subspace: str, w: Array, forces: Array | Sequence[float] | None) -> Array:
    """``u_w`` (6,): the object's displacement (``Δr`` [m], ``Δφ`` [rad]) under the load ``w``
    [N, N·m] from the reference state (the current forces' when given, else the unloaded one),
    the joints' set-points held; zeros in the internal subspace (no displacements there)."""
    if subspace == "internal":
        return np.zeros(6)
    return d.load_displacement(w, None if forces is None else np.asarray(forces, dtype=float))


def theta_of(
    d: Decomposition, subspace: str, w: Array, forces: Array | Sequence[float] | None
) -> tuple[Array, Array, Array]:
    """The program's parameters ``θ = (t0, y0, u_w)`` for a load ``w`` [N, N·m] and current forces
    (None: none): :func:`parameters_of` and :func:`load_displacement_of`, the one place they are
    put together."""
    t0, y0 = parameters_of(d, subspace, w, forces)
    return t0, y0, load_displacement_of(d, subspace, w, forces)


def fiber_width(g: Grasp, d: Decomposition, subspace: str) -> int:
    """``r``, the fiber's coordinates ``z`` the program optimises over, or 0: joint motions that move
    no force matter only where a displacement is bounded (docs/method.md, the joint displacements)."""
    if subspace == "internal" or not g.bounds.displacement_bounded:
        return 0
    return int(d.fiber.shape[1])


def _boxes(g: Grasp, d: Decomposition, subspace: str) -> tuple[Box, ...]:
    """The box limits of a grasp, in the order the rows state them; displacement limits only where
    ``Δq`` exists (not in the internal subspace)."""
    lim, prismatic = g.bounds, d.matrices.prismatic
    names, q = g.joint_names, len(g.joint_names)
    out = []
    if lim.joint_torque is not None:
        out.append(Box("joint_torque", -lim.joint_torque, lim.joint_torque, names, np.zeros(q), prismatic))
    if subspace == "internal":
        return tuple(out)
    if lim.joint_displacement is not None:
        dq = lim.joint_displacement
        out.append(Box("joint_displacement", -dq, dq, names, np.zeros(q), prismatic))
    if lim.joint_position is not None:
        assert lim.configuration is not None  # set with the position bounds
        out.append(Box("joint_position", *lim.joint_position, names, lim.configuration, prismatic))
    for kind, bound in (("object_translation", lim.translation), ("object_rotation", lim.rotation)):
        if bound is not None:
            b = np.full(3, bound)
            out.append(Box(kind, -b, b, ("x", "y", "z"), np.zeros(3), np.zeros(3, dtype=bool)))
    return tuple(out)


def problem_of(
    g: Grasp, d: Decomposition, subspace: str = "active", parametric: bool = False, fiber: bool = True
) -> GraspProblem:
    """State the optimisation of a grasp over its active coordinates (its rows: :func:`.assembly.stated`).

    Parameters
    ----------
    subspace
        ``"active"`` (the method: only ``E`` moves, preload held),
        ``"internal"`` (all of ``N(G)`` moves, as if every internal force were
        controllable: the answer a non-defective analysis would give), or
        ``"designable"`` (``E`` and the preload ``P`` both chosen, every limit of the
        active subspace kept, ``Δq`` from ``E``'s part: one load of a preload design).
    parametric
        With ``(t0, y0, u_w)`` as ``l + e + 6`` extra columns, as the parametric program's rows are
        (:func:`solver.optimisation.assembly.parametric_of`).
    fiber
        Move along the fiber where a displacement is bounded (:func:`fiber_width`); False: over
        ``y`` alone.
    """
    if parametric and subspace == "designable":
        raise ValueError("the designable subspace is stated for one load, not parametrically")
    l, free = subspace_basis(d, subspace).shape
    m, goal, (f_min, f_max) = d.matrices, g.goal, g.bounds.normal_force
    return GraspProblem(
        e=free + (fiber_width(g, d, subspace) if fiber else 0),
        contacts=tuple(Contact(name, model) for name, model in zip(g.contact_names, m.models, strict=True)),
        f_min=f_min,
        f_max=None if np.isinf(f_max) else f_max,
        boxes=_boxes(g, d, subspace),
        kind=goal.kind,
        margin=goal.margin,
        norm=goal.norm,
        pyramid_facets=g.facets,
        n_param=l + free + 6 if parametric else 0,
    )
