"""The force-optimisation problem over the active coordinates ``y`` (docs/method.md, the optimisation).

    t(y) = t0 + E y,   t0 = −G_K^+ w + P s0

Every quantity a constraint or objective needs is an affine function of ``y``,
kept here as ``(a, c)`` with value ``a @ y + c``. This module is pure numpy: it states the
problem, which :mod:`solver.optimisation.backends.cvxpy_` writes readably in cvxpy and the
diagnosis reports in words; its cone program's rows, which Clarabel and qpsolvers solve, are
written from the grasp's matrices by :mod:`solver.optimisation.assembly`.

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
from dataclasses import dataclass, field, replace

import numpy as np

from ..kinematics.grasp import Grasp
from ..linalg import Array, Mask, chop
from ..subspaces.decomposition import Decomposition
from .cone import ConeProgram


@dataclass(frozen=True)
class Affine:
    """``a @ y + c``: ``a`` (k, e) and ``c`` (k,), or (e,) and a scalar."""

    a: Array
    c: Array

    def __call__(self, y: Array) -> Array:
        return self.a @ y + self.c


@dataclass(frozen=True)
class ContactTerms:
    """One contact's normal force, tangential force and normal moment as functions of y.

    ``cone`` stacks the vector bounded by ``μ f_n − s``: ``(f·o1, f·o2)`` for a
    hard finger, ``(f·o1, f·o2, (μ/γ) m_n)`` for a soft finger; empty otherwise.
    """

    name: str
    model: str
    friction: float
    normal: Affine
    cone: Affine

    @property
    def has_margin(self) -> bool:
        return self.model != "complete"


@dataclass(frozen=True)
class Box:
    """``lower ≤ f(y) ≤ upper``, row by row (±inf: no bound on that side).

    ``labels`` name the rows (joint names, or ``x``, ``y``, ``z``); ``offset`` is
    added to ``f`` when the diagnosis reports a value (the current joint
    position, for the URDF's position limits), zeros otherwise.
    """

    kind: str  # joint_torque, joint_displacement, joint_position, object_translation, object_rotation
    f: Affine  # (k, width) and (k,)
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
    """The whole problem over ``y`` (see the module docstring)."""

    e: int  # the variables: y, and the fiber's z where a displacement is bounded
    t0: Array  # (l,) [N, N·m]
    E: Array  # (l, e)
    y0: Array  # (e,) active coordinates of the current forces
    contacts: tuple[ContactTerms, ...]
    f_min: float
    f_max: float | None
    torque: Affine  # τ = J^T t as a function of y, (q, e) and (q,)
    change: Affine  # y − y0 of the active coordinates, (d.e, width) and (d.e,)
    boxes: tuple[Box, ...]
    kind: str
    margin: float  # required margin m [N] (objectives other than max_margin)
    norm: str
    pyramid_facets: int | None  # None: exact cones
    length_scale: float
    slack: Slack | None = field(default=None)
    n_param: int = 0  # parametric form: the affine maps have n_param more columns, for (t0, y0, u_w)
    # its rows (assembly.stated; program.relaxed widens both): a problem changed otherwise keeps
    # the rows it was stated with, so state it again
    program: ConeProgram | None = field(default=None, repr=False)

    @property
    def width(self) -> int:
        """Columns of every affine map: ``e``, plus ``l + e + 6`` in the parametric form."""
        return self.e + self.n_param

    @property
    def margin_contacts(self) -> tuple[ContactTerms, ...]:
        return tuple(c for c in self.contacts if c.has_margin)

    @property
    def maximises_margin(self) -> bool:
        """``max_margin`` with at least one contact that has a margin."""
        return self.kind == "max_margin" and bool(self.margin_contacts)


def _contact_terms(g: Grasp, d: Decomposition, basis: Array, t0: Array) -> tuple[ContactTerms, ...]:
    m = d.matrices
    k = len(m.models)
    # every contact's (f·o1, f·o2, f·n) and (μ/γ) m·n at once, for the columns of the basis and t0:
    # (k, 3, width + 1) and (k, width + 1); a loop per contact costs ~20 numpy calls each
    cols = np.column_stack([basis, t0])
    w = (m.wrench_map @ cols).reshape(k, 6, cols.shape[1])
    frames = np.concatenate([m.tangents, m.normals[:, None, :]], axis=1)  # rows o1, o2, n
    local = frames @ w[:, :3]
    torsion = m.torsion[:, None] * (m.normals[:, None, :] @ w[:, 3:])[:, 0]
    out = []
    for i, (name, model) in enumerate(zip(g.contact_names, m.models, strict=True)):
        if model == "frictionless":  # t's one component is the normal force itself
            row = m.blocks[i].start
            normal = Affine(basis[row], t0[row])
            cone = Affine(np.zeros((0, basis.shape[1])), np.zeros(0))
        else:
            normal = Affine(local[i, 2, :-1], local[i, 2, -1])
            if model == "soft_finger":
                rows = np.vstack([local[i, :2], torsion[i]])
            else:  # a complete contact is bonded: no cone
                rows = local[i, :2] if model == "hard_finger" else local[i, :0]
            cone = Affine(rows[:, :-1], rows[:, -1])
        out.append(ContactTerms(name, model, float(m.friction[i]), normal, cone))
    return tuple(out)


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


def _box(kind: str, f: Affine, lower: Array, upper: Array, labels: list[str], prismatic: Mask) -> Box:
    return Box(kind, f, lower, upper, tuple(labels), np.zeros(len(lower)), prismatic)


def _boxes(
    g: Grasp, d: Decomposition, torque: Affine, change: Affine | None, along: Affine | None, loaded: Affine
) -> tuple[Box, ...]:
    """The box limits of a grasp; displacement limits only where ``Δq`` exists (``along``: the fiber's
    coordinates ``z`` as a function of the variables, when the program moves along it; else None,
    and ``change`` None in the internal subspace; ``loaded``: ``u_w``, the object's displacement
    under the load change, as a function of the variables, (6, width) and (6,))."""
    m, lim = d.matrices, g.bounds
    names = list(g.joint_names)
    out = []
    tau = lim.joint_torque
    if tau is not None:
        out.append(_box("joint_torque", torque, -tau, tau, names, m.prismatic))
    if change is None:
        return tuple(out)
    joints = Affine(d.active_to_joints @ change.a, d.active_to_joints @ change.c)  # Δq = M_q (y − y0) + N z
    if along is not None:
        joints = Affine(joints.a + d.fiber @ along.a, joints.c)
    dq = lim.joint_displacement
    if dq is not None:
        out.append(_box("joint_displacement", joints, -dq, dq, names, m.prismatic))
    position = lim.joint_position
    if position is not None:
        box = _box("joint_position", joints, position[0], position[1], names, m.prismatic)
        assert lim.configuration is not None  # set with the position bounds
        out.append(replace(box, offset=lim.configuration))
    if lim.translation is not None or lim.rotation is not None:
        # Δu = (Δr, Δφ) = u_w + M_u (y − y0) [+ X z]
        moves = Affine(d.active_to_object @ change.a + loaded.a, d.active_to_object @ change.c + loaded.c)
        if along is not None:
            moves = Affine(moves.a + d.fiber_to_object @ along.a, moves.c)
        xyz = ["x", "y", "z"]
        for kind, rows, bound in (
            ("object_translation", slice(0, 3), lim.translation),
            ("object_rotation", slice(3, 6), lim.rotation),
        ):
            if bound is not None:
                b = np.full(3, bound)
                out.append(_box(kind, Affine(moves.a[rows], moves.c[rows]), -b, b, xyz, np.zeros(3, dtype=bool)))
    return tuple(out)


def build_problem(
    g: Grasp, d: Decomposition, subspace: str = "active", parametric: bool = False, fiber: bool = True
) -> GraspProblem:
    """State the optimisation of a grasp over its active coordinates, at its load and current
    forces (``g.load``, ``g.current_forces``; another call's: :meth:`Grasp.at`).

    Parameters
    ----------
    subspace
        ``"active"`` (the method: only ``E`` moves, preload held),
        ``"internal"`` (all of ``N(G)`` moves, as if every internal force were
        controllable: the answer a non-defective analysis would give), or
        ``"designable"`` (``E`` and the preload ``P`` both chosen, every limit of the
        active subspace kept, ``Δq`` from ``E``'s part: one load of a preload design).
    parametric
        State it with ``(t0, y0, u_w)`` as ``l + e + 6`` extra columns (and ``t0 = 0``,
        ``y0 = 0``), as the parametric program's rows are (:func:`solver.optimisation.assembly.parametric_of`).
    fiber
        Move along the fiber where a displacement is bounded (:func:`fiber_width`); False: over
        ``y`` alone.
    """
    m = d.matrices
    # the variables: the coordinates of the basis (y, and the preload's for "designable"), then
    # the fiber's z where a displacement is bounded; z moves joints and the object, no force
    r = fiber_width(g, d, subspace) if fiber else 0
    basis = subspace_basis(d, subspace)
    l, free = basis.shape
    e = free + r
    basis = np.hstack([basis, np.zeros((l, r))])
    if parametric and subspace == "designable":
        raise ValueError("the designable subspace is stated for one load, not parametrically")
    if parametric:  # columns (y, z, t0, y0, u_w): the parameters are t0, the current y, u_w
        t0, y0 = np.zeros(l), np.zeros(free)
        basis = np.hstack([basis, np.eye(l), np.zeros((l, free + 6))])
        change = Affine(np.hstack([np.eye(free, e), np.zeros((free, l)), -np.eye(free), np.zeros((free, 6))]),
                        np.zeros(free))  # fmt: skip
        along = Affine(np.hstack([np.zeros((r, free)), np.eye(r), np.zeros((r, l + free + 6))]), np.zeros(r))
        loaded = Affine(np.hstack([np.zeros((6, e + l + free)), np.eye(6)]), np.zeros(6))
    else:
        t0, y0, u_w = theta_of(d, subspace, g.load, g.current_forces)
        # y − y0 of the basis's coordinates, but of a designable one only the first d.e (a chosen
        # preload moves no joint)
        moving = d.e if subspace == "designable" else free
        change = Affine(np.eye(moving, e), -y0[:moving])
        along = Affine(np.eye(e)[free:], np.zeros(r))
        loaded = Affine(np.zeros((6, e)), u_w)
    JT = m.J.T
    # entries that are round-off of the factors' size are zeroed (exact zeros keep torques exact)
    torque_map = chop(JT @ basis, 1e-13 * float(np.linalg.norm(JT) * np.linalg.norm(basis)))
    torque = Affine(torque_map, JT @ t0)
    goal, f_max = g.goal, g.bounds.normal_force[1]
    return GraspProblem(
        e=e,
        t0=t0,
        E=basis,
        y0=y0,
        contacts=_contact_terms(g, d, basis, t0),
        f_min=g.bounds.normal_force[0],
        f_max=None if np.isinf(f_max) else f_max,
        torque=torque,
        change=change,
        boxes=_boxes(g, d, torque, None if subspace == "internal" else change, along if r else None, loaded),
        kind=goal.kind,
        margin=goal.margin,
        norm=goal.norm,
        pyramid_facets=g.facets,
        length_scale=m.length_scale,
        n_param=l + free + 6 if parametric else 0,
    )
