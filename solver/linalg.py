"""Rank-revealing helpers: every rank decided from singular values, tolerance stated.

Two kinds of tolerance are used (docs/method.md, the decomposition): *relative* to the largest
singular value, for matrices whose columns were equilibrated first; and
*absolute*, for products of orthonormal factors, whose singular values lie in
[0, 1] so that a relative cut would promote round-off to a direction.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


#: Largest size of a matrix whose SVD calls LAPACK directly (see :func:`_svd`).
DIRECT_SVD = 64


@functools.lru_cache(maxsize=256)
def _workspace(rows: int, cols: int) -> int:
    """gesdd's optimal workspace, as numpy asks for it: with the minimal one LAPACK takes another
    path, whose bases differ in round-off (and, where singular values repeat, by a rotation)."""
    return int(lapack.dgesdd_lwork(rows, cols, compute_uv=1, full_matrices=1)[0])


def _svd(m: Array) -> tuple[Array, Array, Array]:
    """The full SVD ``(U, s, V^T)``, by LAPACK's gesdd, as ``np.linalg.svd`` computes it.

    Small matrices go to scipy's gesdd directly: numpy's wrapper costs ~5 µs a call around a
    ~5–20 µs factorisation at a grasp's size, and a decomposition takes six. numpy and scipy
    link their own OpenBLAS builds of the same routine: on 1,500 random matrices up to 128 wide
    both gave the same bits, but where singular values repeat (products of orthonormal bases)
    about 1 % of small matrices get another, equally valid, basis of the repeated subspace, and
    large ones part more often. Up to ``DIRECT_SVD`` (every shipped example and random grasp of up
    to 16 contacts gives the same bits as before); beyond it the wrapper's cost no longer matters.
    """
    r, c = m.shape
    if m.size == 0:
        return np.eye(r), np.zeros(0), np.eye(c)
    if max(r, c) > DIRECT_SVD:
        return np.linalg.svd(m, full_matrices=True)
    u, s, vt, info = lapack.dgesdd(m, compute_uv=1, full_matrices=1, lwork=_workspace(*m.shape))
    if info != 0 or not np.isfinite(s).all():
        raise np.linalg.LinAlgError("SVD did not converge")
    return u, s, vt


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
    q, r = np.linalg.qr(basis @ (basis.T @ _probe(n, k)))
    return q * np.where(np.diag(r) < 0.0, -1.0, 1.0)


@functools.lru_cache(maxsize=64)
def _probe(n: int, k: int) -> Array:
    """``k`` fixed directions in R^n (seeded, read-only)."""
    probe = np.random.default_rng(20261213).standard_normal((n, k))
    probe.flags.writeable = False
    return probe


def leading(m: Array, k: int) -> tuple[Array, Array, Array]:
    """The ``k`` leading singular triplets ``(U_k, s_k, V_k)`` of ``m``."""
    u, s, vt = _svd(m)
    return u[:, :k].copy(), s[:k].copy(), vt[:k].T.copy()


def largest(x: Array) -> float:
    """The largest entry of a nonnegative array, 0 when it is empty (``x.max(initial=0.0)`` takes
    ~3 µs through numpy's Python wrapper, this ~0.5 µs)."""
    return float(x.max()) if x.size else 0.0


def unit_columns(m: Array, tol: float = 0.0) -> tuple[Array, Array]:
    """``m`` with columns scaled to unit norm, and the norms used.

    Columns whose norm is at most ``tol`` times the largest are set to zero
    (norm 1): scaling them up would promote round-off to a direction.
    """
    d = np.linalg.norm(m, axis=0)
    negligible = d <= tol * largest(d)
    d[negligible] = 1.0
    return np.where(negligible, 0.0, m / d), d


def chop(m: Array, tol: Array | float) -> Array:
    """``m`` with entries of magnitude ``≤ tol`` set to zero, and no negative zeros.

    For results: a number that is zero within the stated tolerance is reported as 0.
    """
    return np.where(np.abs(m) <= tol, 0.0, m)  # −0.0 ≤ tol: no negative zero survives; NaN stays NaN
