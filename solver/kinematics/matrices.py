"""Grasp matrix ``G``, hand Jacobian ``J`` and stiffness ``K`` (docs/method.md, conventions).

A contact's block of ``t`` is picked out of its full wrench ``(f, m)`` (world
frame) by a selection ``S_i`` (6×b): ``[n; 0]`` for frictionless, ``[I; 0]``
for a hard finger, ``[[I, 0], [0, n]]`` for a soft finger, ``I`` for complete.
Then ``G_i = W_i S_i`` with ``W_i = [[I, 0], [[c_i − p]×, I]]`` and
``J_i = S_i^T D_i`` with ``D_i`` the 6×q displacement of the link point at
``c_i``; hence ``G^T Δu`` and ``J Δq`` are the same kind of quantity.

Tangent rule: ``o1 = unit(n × e_k)`` with ``e_k`` the world axis least aligned
with ``n`` (the first such axis on a tie), ``o2 = n × o1``; ``(o1, o2, n)`` is
right-handed. The tangents only orient the friction cones; ``t`` is in the
world frame.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..kernels import gjk as kernel
from ..kernels.records import Transmits
from ..linalg import Array, Mask
from ..model.schema import BLOCK_SIZE, CONTACT_MODELS, Contact, Joint
from ..model.spec import GraspSpec
from .resolve import kinematics_of

#: The kernel's code of each contact model.


def _on_path(contacts: list[Contact], joints: list[Joint]) -> Mask:
    """(k, q): True where joint j lies between the base and contact i's link."""
    index = {j.name: i for i, j in enumerate(joints)}
    path: dict[str | None, list[int]] = {None: []}
    for j in joints:  # parents may come after children: walk up each chain
        chain, k = [], j
        while True:
            chain.append(index[k.name])
            if k.parent is None:
                break
            k = joints[index[k.parent]]
        path[j.name] = chain
    rows = [[False] * len(joints) for _ in contacts]  # lists, then one array: per-row fancy indexing costs more
    for row, c in zip(rows, contacts, strict=True):
        for at in path[c.link]:
            row[at] = True
    return np.array(rows, dtype=bool).reshape(len(contacts), len(joints))


def link_point_jacobians(contacts: list[Contact], joints: list[Joint], positions: Array) -> Array:
    """(k, 6, q): each contact's ``D_i``, (linear [m], angular [rad]) displacement of its link point
    per joint: ``(s × (c − o), s)`` for a revolute joint on its path, ``(s, 0)`` for a prismatic one."""
    axes = np.array([j.axis for j in joints], dtype=float).reshape(-1, 3)
    origins = np.array([j.origin for j in joints], dtype=float).reshape(-1, 3)
    revolute = np.array([j.type == "revolute" for j in joints], dtype=np.uint8)
    return kernel.link_point_jacobians(positions, axes, origins, revolute, _on_path(contacts, joints).view(np.uint8))


def structural_compliance(contacts: list[Contact]) -> Array:
    """The diagonal of ``C_s`` (l,): linear [m/N] on forces, angular [rad/(N·m)] on moments; 0 on
    the blocks of contacts whose compliance is split along the normal (:func:`oriented_compliance`)."""
    diag: list[float] = []
    for c in contacts:
        assert c.compliance is not None  # guaranteed by the spec check
        if not c.compliance.diagonal(c.model):
            diag += [0.0] * BLOCK_SIZE[c.model]
            continue
        comp, moments = c.compliance, CONTACT_MODELS[c.model].moments
        # a soft finger's one moment is about the normal: its torsional compliance where given
        on_moments = comp.torsional if len(moments) == 4 and comp.torsional is not None else comp.angular
        assert comp.linear is not None and (on_moments is not None or not any(moments))  # the spec check
        diag += [float(on_moments or 0.0) if moment else comp.linear for moment in moments]
    return np.array(diag, dtype=float)


def oriented_compliance(contacts: list[Contact], blocks: tuple[slice, ...]) -> Array | None:
    """``C_s``'s blocks (l×l) of the contacts whose compliance is split along the normal
    (:meth:`Compliance.block`), zero elsewhere; None when every block is diagonal."""
    split = [i for i, c in enumerate(contacts) if c.compliance is not None and not c.compliance.diagonal(c.model)]
    if not split:
        return None
    l = blocks[-1].stop
    out = np.zeros((l, l))
    for i in split:
        c, b = contacts[i], blocks[i]
        assert c.compliance is not None
        out[b, b] = c.compliance.block(c.model, np.asarray(c.normal, dtype=float))
    return out


@dataclass(frozen=True)
class GraspMatrices:
    """The matrices of one grasp and the per-contact data the cones need.

    Attributes
    ----------
    G : (6, l) grasp matrix.
    J : (l, q) hand Jacobian.
    K : (l, l) stiffness [N/m, N·m/rad].
    compliance : (l, l) ``K^{-1}`` [m/N, rad/(N·m)].
    blocks : slice of ``t`` for each contact.
    normals : (n_contacts, 3) unit normals; ``tangents`` (n_contacts, 2, 3).
    is_moment : (l,) True where a component of ``t`` is a moment [N·m].
    length_scale : L [m], the largest moment arm; scales moments to forces.
    wrench_map : (6 n_contacts, l) block-diagonal ``S_i``: each contact's world
        ``(f, m)`` from its block of ``t``.
    friction, torsion : (n_contacts,) μ and μ/γ [1/m] (0 where they do not apply).
    bonded : (n_contacts,) True for complete contacts (no friction limit, no margin).
    prismatic : (q,) True for a prismatic joint (Δq in m), False for a revolute one (rad).
    servo_compliance : (q,) ``C_q``'s diagonal [rad/(N·m) or m/N] (0 on a rigid servo), or None
        where ``K`` is given whole (matrix form, ``stiffness_matrix``): the servos' share unknown.
    """

    G: Array
    J: Array
    K: Array
    compliance: Array
    blocks: tuple[slice, ...]
    models: tuple[str, ...]
    normals: Array
    tangents: Array
    is_moment: Mask
    length_scale: float
    wrench_map: Array
    friction: Array
    torsion: Array
    bonded: Mask
    prismatic: Mask
    servo_compliance: Array | None

    @functools.cached_property
    def unit_scale(self) -> Array:
        """(l,): 1 on force components, ``L`` on moment components (moments / L compare with forces)."""
        return np.where(self.is_moment, self.length_scale, 1.0)

    @functools.cached_property
    def scalar_units(self) -> Array:
        """(4, 1): the units of a contact's (f_n, f_t, m_n, margin) in force terms: 1, 1, L, 1."""
        return np.array([[1.0], [1.0], [self.length_scale], [1.0]])

    @functools.cached_property
    def torque_gain(self) -> Array:
        """(q,): ``|J^T|`` times ``unit_scale`` [m or 1]: how far round-off of ``t`` moves each torque."""
        return np.abs(self.J.T) @ self.unit_scale


@functools.lru_cache(maxsize=256)  # a grasp's models recur from geometry to geometry
def transmits(models: tuple[str, ...]) -> Transmits:
    """What each contact of these models transmits, from the table of the models, as the kernels
    take it (read-only arrays)."""
    infos = [CONTACT_MODELS[m] for m in models]
    told = Transmits(
        np.array([i.moments.count(False) for i in infos], dtype=np.intc),
        np.array([i.moments.count(True) for i in infos], dtype=np.intc),
        np.array([i.friction for i in infos], dtype=np.uint8),
        np.array([i.torsion for i in infos], dtype=np.uint8),
        np.array([i.bonded for i in infos], dtype=np.uint8),
    )
    for a in told:
        a.flags.writeable = False
    return told


def _blocks(contacts: list[Contact]) -> tuple[slice, ...]:
    out, start = [], 0
    for c in contacts:
        out.append(slice(start, start + BLOCK_SIZE[c.model]))
        start += BLOCK_SIZE[c.model]
    return tuple(out)


def _moment_mask(contacts: list[Contact]) -> Mask:
    return np.array([m for c in contacts for m in CONTACT_MODELS[c.model].moments], dtype=bool)


def _symmetric_and_inverse(k: list[list[float]]) -> tuple[Array, Array]:
    K = np.asarray(k, dtype=float)
    K = 0.5 * (K + K.T)  # checked symmetric to round-off at the boundary
    return K, kernel.inverse_spd(K)


def _stiffness(spec: GraspSpec, J: Array, servo: Array) -> tuple[Array, Array, Array | None]:
    """``(K, K^{-1}, C_q)``: the given stiffness matrix (``C_q`` unknown: None), or
    ``(C_s + J C_q J^T)^{-1}`` with ``C_q = diag(servo)`` (empty: every servo rigid)."""
    if spec.stiffness_matrix is not None:
        return (*_symmetric_and_inverse(spec.stiffness_matrix), None)
    compliance = kernel.compliance(structural_compliance(spec.contacts), J, servo)
    oriented = oriented_compliance(spec.contacts, _blocks(spec.contacts))
    if oriented is not None:
        compliance += oriented
    return kernel.inverse_spd(compliance), compliance, servo if len(servo) else np.zeros(J.shape[1])


def _robot_matrices(spec: GraspSpec, selections: Array) -> tuple[Array, Array, Array, Array, Array | None]:
    """``G``, ``J``, ``K``, ``K^{-1}``, ``C_q`` of the URDF form (kinematics by pinocchio)."""
    from . import urdf

    assert spec.robot is not None
    kin = kinematics_of(spec)
    positions = np.array([c.position for c in spec.contacts], dtype=float)
    G = kernel.grasp_matrix(positions, np.asarray(spec.reference_point, dtype=float), selections)
    models = transmits(tuple(c.model for c in spec.contacts))
    normals = np.array([c.normal for c in spec.contacts], dtype=float)
    d = np.array(urdf.link_point_jacobians(spec, kin)).reshape(len(spec.contacts), 6, len(kin.columns))
    J = kernel.hand_jacobian(models, normals, d)
    if spec.robot.joint_stiffness is None:
        return (G, J, *_stiffness(spec, J, np.zeros(0)))
    servo = 1.0 / urdf.joint_stiffness(spec.robot, kin.joint_names)
    return (G, J, *_stiffness(spec, J, servo))


def _prismatic(spec: GraspSpec, q: int) -> Mask:
    """Which of the ``q`` joints are prismatic."""
    if spec.robot is not None:
        return np.asarray(kinematics_of(spec).prismatic, dtype=bool)
    if spec.matrices is not None:
        types = spec.matrices.joint_types or ["revolute"] * q
        return np.array([t == "prismatic" for t in types], dtype=bool)
    return np.array([j.type == "prismatic" for j in spec.joints], dtype=bool)


def grasp_matrices(spec: GraspSpec) -> GraspMatrices:
    """Build (or take) ``G``, ``J``, ``K`` for a validated spec."""
    contacts = spec.contacts
    normals = np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3)
    models = transmits(tuple(c.model for c in contacts))
    selections = kernel.wrench_map(models, normals)
    is_moment = _moment_mask(contacts)
    if spec.robot is not None:
        G, J, K, compliance, servo = _robot_matrices(spec, selections)
    elif spec.matrices is not None:
        G = np.asarray(spec.matrices.G, dtype=float)
        J = np.asarray(spec.matrices.J, dtype=float)  # checked l × q (l ≥ 1)
        if spec.matrices.K is not None:
            (K, compliance), servo = _symmetric_and_inverse(spec.matrices.K), None
        else:  # the spec check requires joint_stiffness and every contact's compliance
            assert spec.matrices.joint_stiffness is not None
            K, compliance, servo = _stiffness(spec, J, 1.0 / np.array(spec.matrices.joint_stiffness, dtype=float))
    else:
        positions = np.array([c.position for c in contacts], dtype=float).reshape(-1, 3)
        G = kernel.grasp_matrix(positions, np.asarray(spec.reference_point, dtype=float), selections)
        J = kernel.hand_jacobian(models, normals, link_point_jacobians(contacts, spec.joints, positions))
        # with no stiffness matrix every joint has a stiffness: the spec check requires it
        given = [] if spec.stiffness_matrix is not None else [1.0 / float(j.stiffness or 0.0) for j in spec.joints]
        K, compliance, servo = _stiffness(spec, J, np.array(given))
    return GraspMatrices(
        G=G,
        J=J,
        K=K,
        compliance=compliance,
        blocks=_blocks(contacts),
        models=tuple(c.model for c in contacts),
        normals=normals,
        tangents=kernel.tangent_bases(normals),
        wrench_map=selections,
        friction=np.array([c.mu for c in contacts]),
        torsion=np.array([c.torsion_gain for c in contacts]),
        bonded=np.array([CONTACT_MODELS[c.model].bonded for c in contacts]),
        prismatic=_prismatic(spec, J.shape[1]),
        servo_compliance=servo,
        is_moment=is_moment,
        length_scale=kernel.length_scale(G, is_moment.view(np.uint8), compliance),
    )
