"""The active/preload decomposition in numpy, as graspopt computed it before its compiled kernel
(solver/kernels/bases.pyx): the oracle the kernel is tested against, step for step.

Every rank is decided from singular values with the tolerance stated: relative to the largest for
matrices whose columns were equilibrated, absolute for products of orthonormal factors.
"""

from __future__ import annotations

import numpy as np
from graspopt.solver.linalg import Array, chop, largest, probe


def _svd(m: Array) -> tuple[Array, Array, Array]:
    if m.size == 0:
        return np.eye(m.shape[0]), np.zeros(0), np.eye(m.shape[1])
    return np.linalg.svd(m, full_matrices=True)


def _rank(s: Array, tol: float, relative: bool) -> int:
    if s.size == 0:
        return 0
    cut = tol * s[0] if relative else tol
    return int(np.count_nonzero(s > cut))


def null_space(m: Array, tol: float, relative: bool = True) -> Array:
    """Orthonormal basis (columns) of the null space of ``m``."""
    _, s, vt = _svd(m)
    return vt[_rank(s, tol, relative) :].T.copy()


def range_space(m: Array, tol: float, relative: bool = False) -> Array:
    """Orthonormal basis (columns) of the range of ``m``."""
    u, s, _ = _svd(m)
    return u[:, : _rank(s, tol, relative)].copy()


def subspaces(m: Array, tol: float, relative: bool = True) -> tuple[Array, Array, Array]:
    """``(range, null, left null)``: orthonormal bases of R(m), N(m) and N(m^T) from one SVD
    (one rank decision for all three)."""
    u, s, vt = _svd(m)
    r = _rank(s, tol, relative)
    return u[:, :r].copy(), vt[r:].T.copy(), u[:, r:].copy()


def canonical(basis: Array) -> Array:
    """An orthonormal basis of the span of ``basis`` (orthonormal columns) that depends on the
    subspace alone: the Q factor of its projector applied to fixed directions.

    Where singular values repeat (a product of orthonormal bases has them all 1) an SVD's basis
    is any rotation of the subspace, and which one follows round-off, down to the memory
    alignment of equal inputs; results would then differ between processes. The fixed
    directions are seeded pseudo-random ones, so that none is near-orthogonal to the subspace
    but by a fluke of measure zero.
    """
    n, k = basis.shape
    if k < 2:  # a line is its unit vector up to sign: the caller fixes the sign
        return basis
    q, r = np.linalg.qr(basis @ (basis.T @ probe(n, k)))
    return q * np.where(np.diag(r) < 0.0, -1.0, 1.0)


def leading(m: Array, k: int) -> tuple[Array, Array, Array]:
    """The ``k`` leading singular triplets ``(U_k, s_k, V_k)`` of ``m``."""
    u, s, vt = _svd(m)
    return u[:, :k].copy(), s[:k].copy(), vt[:k].T.copy()


def unit_columns(m, tol=0.0):
    d = np.linalg.norm(m, axis=0)
    negligible = d <= tol * (d.max() if d.size else 0.0)
    d[negligible] = 1.0
    return np.where(negligible, 0.0, m / d), d


def _sign_flips(basis):
    if basis.size == 0:
        return np.ones(basis.shape[1])
    top = basis[np.argmax(np.abs(basis), axis=0), np.arange(basis.shape[1])]
    return np.where(top < 0.0, -1.0, 1.0)


def _k_weighted_pinv(G, K, sw, rank):
    kg = (K @ G.T) / sw
    w, v = np.linalg.eigh((G / sw[:, None]) @ kg)
    keep = np.argsort(w)[::-1][:rank]
    return kg @ ((v[:, keep] / w[keep]) @ v[:, keep].T) / sw


def decompose(G, J, K, unit_scale, L, tol=1e-9):
    """``(rank_G, A, E, P, GK_pinv, active_to_joints, active_to_object, unresisted, range_G)``, as
    the kernel's ``decompose`` returns them."""
    l, q = J.shape
    s, sw = unit_scale, np.array([1.0, 1.0, 1.0, L, L, L])
    Gs = (G / sw[:, None]) * s
    range_G, A_s, free = subspaces(Gs, tol)
    h = A_s.shape[1]
    rank_G = l - h
    JTs, _ = unit_columns((J.T * s).T, tol)
    C_s = null_space(JTs.T, tol)
    B0 = null_space(np.hstack([A_s, -C_s]), tol)
    P_s = canonical(range_space(A_s @ B0[:h], tol))
    P_s = P_s * _sign_flips(P_s)
    p = P_s.shape[1]
    KJ, dq = unit_columns(-(K @ J) / s[:, None], tol)
    KG, du = unit_columns((K @ (G.T / sw)) / s[:, None], tol)
    d = np.concatenate([np.ones(h), dq, du])
    B = null_space(np.hstack([A_s, KJ, KG]), tol) / d[:, None]
    B1, B2, B3 = B[:h], B[h : h + q], B[h + q :]
    U, sv, V = leading(A_s @ B1, h - p)
    flips = _sign_flips(U)
    E_s = U * flips
    lift = V / sv * flips
    unresisted = canonical(free) / sw[:, None]
    if unresisted.size:
        unresisted = unresisted / np.abs(unresisted).max(axis=0)
    return (
        rank_G,
        A_s * s[:, None],
        E_s * s[:, None],
        P_s * s[:, None],
        _k_weighted_pinv(G, K, sw, rank_G),
        B2 @ lift,
        (B3 @ lift) / sw[:, None],
        unresisted,
        range_G,
    )


def displacement_map(joints: Array, obj: Array, L: float, prismatic: Array) -> tuple[Array, Array]:
    """``Decomposition.displacement_map`` in numpy: ``(M, g)``, ``(Δq, Δu) = M Δy`` stacked; the
    object's entries of round-off of both maps' scale (1e-12, in metres per unit: rotations and
    revolute joints through L) zeroed, then each map's of its own (1e-12; rotations through L);
    and ``g`` the row sums of ``|M|``."""
    unit = np.array([1.0, 1.0, 1.0, L, L, L])[:, None]
    by_joint = np.where(prismatic, 1.0, L)[:, None]
    obj = chop(obj, 1e-12 * max(largest(np.abs(joints * by_joint)), largest(np.abs(obj * unit))) / unit)
    joints = chop(joints, 1e-12 * largest(np.abs(joints)))
    obj = chop(obj, 1e-12 * largest(np.abs(obj * unit)) / unit)
    M = np.vstack([joints, obj])
    return M, np.abs(M).sum(axis=1)


def joint_fiber(m, GK_pinv: Array, e: int) -> tuple[Array, Array]:
    """The bases kernel's fiber in numpy (its oracle): ``(N, X)``, an orthonormal basis of the
    joint motions that change no contact force, and the object's motion along each.

    ``M = (I − G_K^+ G) K J`` maps ``Δq`` to ``Δt`` with ``Δu`` from equilibrium; its range is
    R(E), so its null space has dimension ``r = q − e``, taken as the last ``r`` right singular
    vectors (rows in scaled units, moments divided by ``L``). Along them ``J N = G^T X``: the
    object follows the hand rigidly, ``X`` the least-squares solution (no free-motion part).
    """
    J, K, G = m.J, m.K, m.G
    q = J.shape[1]
    if q == e:  # every joint motion changes the forces (the paper's examples)
        return np.zeros((q, 0)), np.zeros((6, 0))
    KJ = K @ J
    M = (KJ - GK_pinv @ (G @ KJ)) / m.unit_scale[:, None]
    N = np.linalg.svd(M, full_matrices=True)[2][e:].T
    # a basis of the subspace alone (an SVD's rotates with round-off): the Q factor of its
    # projector applied to fixed directions, each column's largest entry positive
    N = np.linalg.qr(N @ (N.T @ probe(q, q - e)))[0]
    N = N * np.where(N[np.abs(N).argmax(axis=0), np.arange(q - e)] < 0.0, -1.0, 1.0)
    X = np.linalg.lstsq(G.T, J @ N, rcond=None)[0]
    return N, X
