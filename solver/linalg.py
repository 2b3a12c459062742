"""Array types and the small helpers the numeric layers share.

The rank-revealing factorisations themselves are in the compiled kernels (solver/kernels/), each
rank decided from singular values with the tolerance stated (docs/method.md, the decomposition).
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


@functools.lru_cache(maxsize=64)
def probe(n: int, k: int) -> Array:
    """``k`` fixed directions in R^n (seeded, read-only), that make a basis canonical.

    Where singular values repeat (a product of orthonormal bases has them all 1) an SVD's basis
    is any rotation of the subspace, and which one follows round-off, down to the memory
    alignment of equal inputs; results would then differ between processes. The kernel takes
    instead the Q factor of the subspace's projector applied to these directions, which depends
    on the subspace alone. They are pseudo-random, so that none is near-orthogonal to the
    subspace but by a fluke of measure zero.
    """
    directions = np.random.default_rng(20261213).standard_normal((n, k))
    directions.flags.writeable = False
    return directions


def largest(x: Array) -> float:
    """The largest entry of a nonnegative array, 0 when it is empty (``x.max(initial=0.0)`` goes
    through numpy's Python wrapper of the reduction; this does not)."""
    return float(x.max()) if x.size else 0.0


def chop(m: Array, tol: Array | float) -> Array:
    """``m`` with entries of magnitude ``≤ tol`` set to zero, and no negative zeros.

    For results: a number that is zero within the stated tolerance is reported as 0.
    """
    return np.where(np.abs(m) <= tol, 0.0, m)  # −0.0 ≤ tol: no negative zero survives; NaN stays NaN
