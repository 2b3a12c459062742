"""``G``, ``J`` and ``K`` in numpy, from their definitions (solver/kinematics/matrices.py): the
oracle the compiled kernel (solver/kernels/gjk.pyx) is tested against, step for step.
"""

from __future__ import annotations

import numpy as np

# the joints' paths and the structural compliances are Python's work, not the kernel's: shared
from graspopt.solver.kinematics.matrices import _on_path, structural_compliance
from graspopt.solver.linalg import Array, Mask
from graspopt.solver.model.schema import BLOCK_SIZE
from graspopt.solver.model.spec import GraspSpec

_EYE3, _EYE6 = np.eye(3), np.eye(6)


def cross(a: Array, b: Array) -> Array:
    """Row-wise ``a × b`` of (..., 3) arrays, by np.cross's formula (np.cross costs ~15 µs a call
    at this size, this ~3 µs: a grasp's geometry is a few dozen 3-vectors)."""
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], axis=-1)


def tangent_bases(normals: Array) -> Array:
    """(k, 2, 3): the tangents ``(o1, o2)`` of unit normals (k, 3), by the rule above."""
    axes = _EYE3[np.argmin(np.abs(normals), axis=1)]  # argmin takes the first on a tie
    o1 = cross(normals, axes)
    o1 /= np.sqrt((o1 * o1).sum(axis=1))[:, None]
    return np.stack([o1, cross(normals, o1)], axis=1)


def selection(model: str, n: Array) -> Array:
    """``S_i`` (6×b): the components of ``(f, m)`` a contact model transmits."""
    s = np.zeros((6, BLOCK_SIZE[model]))
    if model == "frictionless":
        s[:3, 0] = n
    elif model == "hard_finger":
        s[:3, :3] = _EYE3
    elif model == "soft_finger":
        s[:3, :3] = _EYE3
        s[3:, 3] = n
    else:
        s[:, :] = _EYE6
    return s


def wrench_map(models: tuple[str, ...], normals: Array, blocks: tuple[slice, ...]) -> Array:
    """(6k, l): the block-diagonal ``S_i``, written in place (scipy's block_diag costs ~40 µs)."""
    l = blocks[-1].stop if blocks else 0
    s = np.zeros((6 * len(models), l))
    for i, (model, blk) in enumerate(zip(models, blocks, strict=True)):
        s[6 * i : 6 * i + 6, blk] = selection(model, normals[i])
    return s


def grasp_matrix(positions: Array, reference_point: Array, selections: Array) -> Array:
    """``G`` (6×l): contact wrench on the object ``= G t``, moments about ``p``.

    ``positions`` (k, 3) [m]; ``selections`` the (6k, l) wrench map. Column by column, a
    contact's force ``f`` gives ``(f, (c_i − p) × f)`` and its moment ``m`` gives ``(0, m)``.
    Written with products and differences, not a matrix product: BLAS's fused multiply-adds
    leave ~1e-19 where ``(c_i − p) × n`` cancels exactly (a normal through ``p``), and such a
    round-off arm would set the length scale.
    """
    k, l = len(positions), selections.shape[1]
    per_contact = selections.reshape(k, 6, l)
    force = per_contact[:, :3]  # (k, 3, l): every column is one contact's
    r = np.broadcast_to((positions - reference_point)[:, None, :], (k, l, 3))
    moment = per_contact[:, 3:] + cross(r, force.transpose(0, 2, 1)).transpose(0, 2, 1)
    return np.concatenate([force.sum(axis=0), moment.sum(axis=0)])


def hand_jacobian(models: tuple[str, ...], normals: Array, blocks: tuple[slice, ...], d: Array) -> Array:
    """``J`` (l×q) from the link points' displacements ``d`` (k, 6, q): ``J_i = S_i^T D_i``, the rows
    a contact model transmits, written out (see :func:`grasp_matrix` on products)."""
    lin, ang = d[:, :3], d[:, 3:]
    n_lin = (normals[:, :, None] * lin).sum(axis=1)  # n · (linear displacement), (k, q)
    n_ang = (normals[:, :, None] * ang).sum(axis=1)
    J = np.zeros((blocks[-1].stop if blocks else 0, d.shape[2]))
    for i, (model, blk) in enumerate(zip(models, blocks, strict=True)):
        r = blk.start
        if model == "frictionless":
            J[r] = n_lin[i]
            continue
        J[r : r + 3] = lin[i]
        if model == "soft_finger":
            J[r + 3] = n_ang[i]
        elif model == "complete":
            J[r + 3 : r + 6] = ang[i]
    return J


def link_point_jacobians(joints, positions: Array, on_path) -> Array:
    """(k, 6, q): each contact's ``D_i``, (linear [m], angular [rad]) displacement of its link point
    per joint: ``(s × (c − o), s)`` for a revolute joint on its path, ``(s, 0)`` for a prismatic one."""
    axes = np.array([j.axis for j in joints], dtype=float).reshape(-1, 3)
    origins = np.array([j.origin for j in joints], dtype=float).reshape(-1, 3)
    revolute = np.array([j.type == "revolute" for j in joints], dtype=bool)
    lin = np.where(revolute[:, None], cross(axes, positions[:, None, :] - origins), axes)  # (k, q, 3)
    ang = np.broadcast_to(np.where(revolute[:, None], axes, 0.0), lin.shape)
    d = np.concatenate([lin, ang], axis=2) * on_path[:, :, None]  # (k, q, 6)
    return d.transpose(0, 2, 1)


def length_scale(G: Array, is_moment: Mask, compliance: Array) -> float:
    """Length L [m] that makes moments comparable to forces (``m / L`` in N).

    The larger of the longest moment arm in ``G`` and, when some component is
    a moment, the compliance ratio ``sqrt(c_linear / c_angular)``; the second
    keeps L sensible when every contact sits at the reference point. Both are
    read off the matrices, so that both spec forms scale the same way; 1 when
    neither is defined.
    """
    arms = np.linalg.norm(G[3:, ~is_moment], axis=0)
    top = arms.max() if arms.size else 0.0
    c = np.diag(compliance)
    if is_moment.any() and (~is_moment).any():
        top = max(top, float(np.sqrt(c[~is_moment].mean() / c[is_moment].mean())))
    return top if top > 0.0 else 1.0


def _inverse_spd(m: Array) -> Array:
    c = np.linalg.cholesky(m)
    ci = np.linalg.solve(c, np.eye(len(m)))
    return ci.T @ ci


def geometry(spec: GraspSpec) -> dict[str, object]:
    """A geometry-form spec's matrices, as ``grasp_matrices`` gives them."""
    contacts, joints = spec.contacts, spec.joints
    normals = np.array([c.normal for c in contacts], dtype=float)
    models = tuple(c.model for c in contacts)
    blocks, start = [], 0
    for c in contacts:
        blocks.append(slice(start, start + BLOCK_SIZE[c.model]))
        start += BLOCK_SIZE[c.model]
    positions = np.array([c.position for c in contacts], dtype=float)
    S = wrench_map(models, normals, tuple(blocks))
    G = grasp_matrix(positions, np.asarray(spec.reference_point, dtype=float), S)
    J = hand_jacobian(
        models, normals, tuple(blocks), link_point_jacobians(joints, positions, _on_path(contacts, joints))
    )
    if spec.stiffness_matrix is not None:
        K = np.asarray(spec.stiffness_matrix, dtype=float)
        K = 0.5 * (K + K.T)
        C = _inverse_spd(K)
    else:
        servo = np.array([1.0 / float(j.stiffness or 0.0) for j in joints])
        C = np.diag(structural_compliance(contacts)) + (J * servo) @ J.T
        K = _inverse_spd(C)
    is_moment = np.array(
        [
            m
            for c in contacts
            for m in {
                "frictionless": [False],
                "hard_finger": [False] * 3,
                "soft_finger": [False] * 3 + [True],
                "complete": [False] * 3 + [True] * 3,
            }[c.model]
        ],
        dtype=bool,
    )
    return {
        "G": G,
        "J": J,
        "K": K,
        "compliance": C,
        "wrench_map": S,
        "tangents": tangent_bases(normals),
        "length_scale": length_scale(G, is_moment, C),
        "is_moment": is_moment,
    }


def facing_away(positions: Array, normals: Array, reference: Array, away: float) -> list[int]:
    """The contacts whose normal points away from the object, seen from the reference point and the
    contacts' centroid (solver/kinematics/plausibility.py), in numpy: the kernel's oracle."""
    insides = np.array([reference, positions.mean(axis=0)])
    size = max(float(np.abs(positions - insides[0]).max(initial=0.0)), 1e-300)
    towards = insides[None, :, :] - positions[:, None, :]  # (k, 2, 3): from each contact to each estimate
    lengths = np.linalg.norm(towards, axis=2)
    seen = lengths > 1e-9 * size  # an estimate at the contact itself says nothing
    cosines = np.einsum("kij,kj->ki", towards, normals) / np.where(seen, lengths, 1.0)
    return np.flatnonzero(seen.any(axis=1) & np.all(~seen | (cosines < away), axis=1)).tolist()
