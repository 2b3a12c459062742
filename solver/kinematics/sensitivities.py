"""How a grasp's matrices move with each number of its spec: one linear map per geometry, which
takes the value's adjoints (solver/results/adjoints.py) to its derivative by each number
(docs/results.md, gradients).

Contact ``i``'s block of ``t`` enters through its selection ``S_i`` (6 × b, affine in its normal),
``G_i = [S_f; [c_i − p]× S_f + S_m]``, ``J_i = S_iᵀ D_i`` (``D_i`` its link point's displacement
per joint, whose linear rows move by ``ω_j × dc`` when the point moves), its rows ``R_i`` over
``t`` (``f·n``, ``f·o1``, ``f·o2``, ``m·n``; the tangents by the tangent rule of
solver/kinematics/matrices.py) and its compliance block. In the matrix form ``G`` and ``J`` are
given: a normal orients the cones alone, and there are no positions.

The value's change is ``⟨ḡ_G, dG⟩ + ⟨ḡ_J, dJ⟩ + ⟨ḡ_C, dC_s⟩ + ⟨Ξ, dR⟩`` plus its partials in μ,
μ/γ and the servos' compliances, with ``Ξ_i = ρ_i t_iᵀ``: linear in the adjoints, so each number's
row of :attr:`Sensitivity.T` is its ``(dG, dJ, dC_s, dR, …)``, flattened as :func:`flat` lays the
adjoints out. Made once per geometry: a call pays one product.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import sparse

from ..kernels import gjk as kernel
from ..linalg import Array
from ..model.schema import Compliance, Contact
from ..model.spec import GraspSpec
from .matrices import GraspMatrices, link_point_jacobians, transmits
from .resolve import kinematics_of

#: The contact fields of the block, in order, and how many numbers each has (compliance: per field).
FIELDS = ("position", "normal", "friction", "torsional_friction", "compliance")


@dataclass(frozen=True)
class Adjoints:
    """``dV`` against each quantity's change: ``G`` (6, l), ``J`` (l, q), ``compliance`` (l, l,
    symmetric) and ``servo`` (q,), the total and the servos' compliances (None where ``K`` is
    given whole); per contact ``rows`` (k, 4), the weights of ``dR·t_i`` for its rows ``R`` over
    ``t``, ``(f·n, f·o1, f·o2, m·n)``; ``friction`` and ``torsion`` (k,), the partials in μ and
    μ/γ where the rows hold them. ``t`` (l,) [N, N·m] is the optimum's, which ``dR`` acts on.
    ``bounds`` (q,) is d value / d q through the URDF position limits' rows alone."""

    G: Array
    J: Array
    compliance: Array | None
    servo: Array | None
    rows: Array
    friction: Array
    torsion: Array
    t: Array
    bounds: Array  # (q,): the URDF position limits' pull, d value / d q through q_min − q and q_max − q


@dataclass(frozen=True)
class Sensitivity:
    """``T`` (numbers, adjoints), sparse: each of the spec's numbers' row; ``layout`` names each row
    ``(contact index, field, key)`` or ``(joint index, "stiffness", None)``, in the block's order."""

    T: sparse.csr_array
    layout: tuple[tuple[int, str, str | None], ...]


def flat(adj: Adjoints, m: GraspMatrices) -> Array:
    """The adjoints as ``T`` takes them: ``ḡ_G``, ``ḡ_J``, ``ḡ_C``, ``Ξ`` (4, l), μ's and μ/γ's
    partials, the servos'."""
    l, q, k = m.J.shape[0], m.J.shape[1], len(m.models)
    xi = np.zeros((4, l))
    for i, b in enumerate(m.blocks):
        xi[:, b] = np.outer(adj.rows[i], adj.t[b])
    C = np.zeros((l, l)) if adj.compliance is None else adj.compliance
    servo = np.zeros(q) if adj.servo is None else adj.servo
    parts = [adj.G.ravel(), adj.J.ravel(), C.ravel(), xi.ravel(), adj.friction, adj.torsion, servo, adj.bounds]
    assert sum(len(p) for p in parts) == _width(l, q, k)
    return np.concatenate(parts)


def _width(l: int, q: int, k: int) -> int:
    return 6 * l + l * q + l * l + 4 * l + 2 * k + 2 * q


class _Rows:
    """``T``'s rows as they are written: a zero row of the adjoints' layout, filled by part."""

    def __init__(self, m: GraspMatrices) -> None:
        self.l, self.q, self.k = m.J.shape[0], m.J.shape[1], len(m.models)
        l, q = self.l, self.q
        ends = np.cumsum([6 * l, l * q, l * l, 4 * l, self.k, self.k, q, q])
        names = ("G", "J", "C", "R", "mu", "tau", "servo", "bounds")
        self.starts = dict(zip(names, np.r_[0, ends[:-1]], strict=True))
        self.rows: list[Array] = []
        self.layout: list[tuple[int, str, str | None]] = []

    def add(self, where: tuple[int, str, str | None], **parts: Array | dict[int, float]) -> None:
        self.append(where, self.row(**parts))

    def append(self, where: tuple[int, str, str | None], row: Array) -> None:
        self.rows.append(row)
        self.layout.append(where)

    def find(self, where: tuple[int, str, str | None]) -> Array:
        return self.rows[self.layout.index(where)]

    def row(self, **parts: Array | dict[int, float]) -> Array:
        row = np.zeros(_width(self.l, self.q, self.k))
        for name, value in parts.items():
            start = int(self.starts[name])
            if isinstance(value, dict):
                for index, v in value.items():
                    row[start + index] += v
            else:
                row[start : start + value.size] += value.ravel()
        return row


def sensitivity_of(spec: GraspSpec, m: GraspMatrices) -> Sensitivity:
    """The linear map of a validated spec whose matrices are ``m`` (see the module)."""
    D = _link_point_jacobians(spec)
    rows = _Rows(m)
    for i, c in enumerate(spec.contacts):
        _contact_rows(rows, spec, m, i, c, D)
    names, k = _stiffnesses(spec)
    for j, _ in enumerate(names):
        if k is not None and np.isfinite(k[j]):  # C_q = 1/k
            rows.add((j, "stiffness", None), servo={j: -1.0 / k[j] ** 2})
    if spec.robot is not None and D is not None:
        for j in range(m.J.shape[1]):
            rows.append((j, "configuration", None), _configuration_row(rows, spec, m, D, j))
    T = np.vstack(rows.rows) if rows.rows else np.zeros((0, _width(rows.l, rows.q, rows.k)))
    return Sensitivity(sparse.csr_array(T), tuple(rows.layout))  # each row is one contact's or joint's


def _configuration_row(rows: _Rows, spec: GraspSpec, m: GraspMatrices, D: Array, k: int) -> Array:
    """Actuated joint ``k``'s row, the contact points fixed on their links: each point moves by
    ``ċ = D[:3, k]`` and its normal by ``ω × n`` (``ω = D[3:, k]``), which the positions' and the
    normals' rows state; the displacement columns of the joints beyond ``k`` turn with ``ω`` besides
    (``dD_j = ω × D_j``, less the ``ω_j × ċ`` that the point's own move already counts); and the URDF
    position limits move by ``−dq``."""
    out = rows.row(bounds={k: 1.0})
    beyond = _beyond(spec)
    for i, c in enumerate(spec.contacts):
        moved, w = D[i, :3, k], D[i, 3:, k]
        if c.link is None or not (moved.any() or w.any()):
            continue
        turned = np.cross(w, m.normals[i])
        for a in range(3):
            out = out + moved[a] * rows.find((i, "position", str(a))) + turned[a] * rows.find((i, "normal", str(a)))
        dD = np.zeros((6, m.J.shape[1]))
        for j in np.flatnonzero(beyond[k]):
            dD[:3, j] = np.cross(w, D[i, :3, j]) - np.cross(D[i, 3:, j], moved)
            dD[3:, j] = np.cross(w, D[i, 3:, j])
        dJ = np.zeros(m.J.shape)
        b = m.blocks[i]
        dJ[b] = m.wrench_map[6 * i : 6 * i + 6, b].T @ dD
        out = out + rows.row(J=dJ)
    return out


def _beyond(spec: GraspSpec) -> Array:
    """(q, q): True where actuated joint ``j`` is ``k`` or lies beyond it (``k`` on its chain)."""
    kin = kinematics_of(spec)
    model = kin.model
    ids = [model.getJointId(n) for n in kin.joint_names]
    out = np.zeros((len(ids), len(ids)), dtype=bool)
    for j, joint in enumerate(ids):
        chain, at = set(), joint
        while at > 0:
            chain.add(at)
            at = model.parents[at]
        out[:, j] = [k in chain for k in ids]
    return out


def _link_point_jacobians(spec: GraspSpec) -> Array | None:
    """(k, 6, q) ``D_i``, or None in the matrix form."""
    if spec.matrices is not None:
        return None
    if spec.robot is not None:
        from . import urdf

        return np.array(urdf.link_point_jacobians(spec, kinematics_of(spec)))
    positions = np.array([c.position for c in spec.contacts], dtype=float)
    return link_point_jacobians(spec.contacts, spec.joints, positions)


def _contact_rows(rows: _Rows, spec: GraspSpec, m: GraspMatrices, i: int, c: Contact, D: Array | None) -> None:
    b, (l, q) = m.blocks[i], m.J.shape
    S = m.wrench_map[6 * i : 6 * i + 6, b]
    if D is not None:
        for a, dc in enumerate(np.eye(3)):  # dG = [dc]× S_f on the moment rows; dD_lin = ω_j × dc
            dG, dJ = np.zeros((6, l)), np.zeros((l, q))
            dG[3:, b] = np.cross(dc, S[:3].T).T
            dJ[b] = S[:3].T @ np.cross(D[i, 3:].T, dc).T
            rows.add((i, "position", str(a)), G=dG, J=dJ)
    tangents = [_along_normal(spec, m, i, c, D, dn) for dn in m.tangents[i]]
    for a in range(3):  # the world components: Σ_k o_k[a] × (along o_k)
        parts = {key: tangents[0][key] * m.tangents[i][0][a] + tangents[1][key] * m.tangents[i][1][a]
                 for key in tangents[0]}  # fmt: skip
        rows.add((i, "normal", str(a)), **parts)
    if c.mu > 0.0:
        tau = {i: 1.0 / c.torsional_friction} if m.torsion[i] and c.torsional_friction else {}
        rows.add((i, "friction", None), mu={i: 1.0}, tau=tau)
    if m.torsion[i] and c.torsional_friction:
        rows.add((i, "torsional_friction", None), tau={i: -c.mu / c.torsional_friction**2})
    if c.compliance is not None and _own_compliance(spec, m):
        for field, unit in _compliance_units(c, m.normals[i]).items():
            dC = np.zeros((l, l))
            dC[b, b] = unit
            rows.add((i, "compliance", field), C=dC)


def _along_normal(
    spec: GraspSpec, m: GraspMatrices, i: int, c: Contact, D: Array | None, dn: Array
) -> dict[str, Array]:
    """``(dG, dJ, dR, dC_s)`` as contact ``i``'s unit normal turns toward ``dn`` (a unit tangent)."""
    b, n, (l, q) = m.blocks[i], m.normals[i], m.J.shape
    S = m.wrench_map[6 * i : 6 * i + 6, b]
    one = transmits((c.model,))
    dS = kernel.wrench_map(one, dn[None]) - kernel.wrench_map(one, np.zeros((1, 3)))  # affine in n
    o1, o2 = m.tangents[i]
    do1, do2 = _tangents_along(n, o1, dn)
    dR = np.zeros((4, l))
    dR[:, b] = np.vstack([dn @ S[:3] + n @ dS[:3], do1 @ S[:3] + o1 @ dS[:3],
                          do2 @ S[:3] + o2 @ dS[:3], dn @ S[3:] + n @ dS[3:]])  # fmt: skip
    out = {"R": dR}
    if D is not None:
        arm = np.asarray(c.position, dtype=float) - np.asarray(spec.reference_point, dtype=float)
        dG, dJ = np.zeros((6, l)), np.zeros((l, q))
        dG[:, b] = np.vstack([dS[:3], np.cross(arm, dS[:3].T).T + dS[3:]])
        dJ[b] = dS.T @ D[i]
        out |= {"G": dG, "J": dJ}
    if c.compliance is not None and _own_compliance(spec, m) and not c.compliance.diagonal(c.model):
        # the block is quadratic in n: half its difference at n ± dn is its derivative along dn, exactly
        dC = np.zeros((l, l))
        dC[b, b] = 0.5 * (c.compliance.block(c.model, n + dn) - c.compliance.block(c.model, n - dn))
        out["C"] = dC
    return out


def _tangents_along(n: Array, o1: Array, dn: Array) -> tuple[Array, Array]:
    """``(do1, do2)`` of the tangent rule ``o1 = unit(n × e)``, ``o2 = n × o1`` as ``n`` moves by ``dn``
    (``e`` the world axis least aligned with ``n``, kept)."""
    e = np.zeros(3)
    e[int(np.argmin(np.abs(n)))] = 1.0
    u = np.cross(n, e)
    du = np.cross(dn, e)
    do1 = (du - o1 * (o1 @ du)) / np.linalg.norm(u)
    return do1, np.cross(dn, o1) + np.cross(n, do1)


def _own_compliance(spec: GraspSpec, m: GraspMatrices) -> bool:
    """Whether ``K`` is built from the contacts' compliances (not given whole)."""
    return m.servo_compliance is not None and spec.stiffness_matrix is None


def _compliance_units(c: Contact, n: Array) -> dict[str, Array]:
    """The block of each given field of the contact's compliance at 1, the others 0: it is linear in them."""
    given = c.compliance
    assert given is not None
    fields = [f for f in ("linear", "normal", "tangential", "angular", "torsional") if getattr(given, f) is not None]
    return {
        f: Compliance.model_construct(None, **{k: (1.0 if k == f else 0.0) for k in fields}).block(c.model, n)
        for f in fields
    }


def _stiffnesses(spec: GraspSpec) -> tuple[list[str], Array | None]:
    """The joints' names and servo stiffnesses [N·m/rad or N/m] (None where ``K`` is given whole)."""
    names = list(spec.joint_names)
    if spec.stiffness_matrix is not None:
        return names, None
    if spec.robot is not None:
        from . import urdf

        if spec.robot.joint_stiffness is None:
            return names, None
        return names, urdf.joint_stiffness(spec.robot, tuple(names))
    if spec.matrices is not None:
        given = spec.matrices.joint_stiffness
        return names, None if given is None or spec.matrices.K is not None else np.array(given, dtype=float)
    return names, np.array([j.stiffness for j in spec.joints], dtype=float)


def unflattened(
    spec: GraspSpec, s: Sensitivity, numbers: list[float | None]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The block's ``contacts`` and ``joints`` from the numbers of ``T``'s rows (None: a kink)."""
    contacts: list[dict[str, Any]] = [{"name": c.name} | dict.fromkeys(FIELDS) for c in spec.contacts]
    joints: list[dict[str, Any]] = [{"name": n, "stiffness": None, "configuration": None} for n in spec.joint_names]
    for (index, field, key), v in zip(s.layout, numbers, strict=True):
        if field in ("stiffness", "configuration"):
            joints[index][field] = v
        elif field in ("position", "normal"):
            contacts[index][field] = (contacts[index][field] or []) + [v]
        elif field == "compliance":
            contacts[index][field] = (contacts[index][field] or {}) | {key: v}
        else:
            contacts[index][field] = v
    return contacts, joints
