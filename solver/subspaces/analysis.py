"""The subspaces of a grasp, cached by geometry, and the ``analysis`` block of its results
(docs/results.md, ``analysis``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import cache
from ..kinematics.grasp import Grasp
from ..linalg import chop
from .decomposition import Decomposition, decompose


def decomposition_of(g: Grasp) -> Decomposition:
    """The decomposition of a grasp, reused when the geometry repeats, its ``Δq`` maps in the
    metric of the objective's joint weights when given."""
    key = cache.digest("decomposition", g.geometry)
    d = cache.shared.get(key, lambda: decompose(g.matrices, g.rank_tolerance), _size)
    weights = g.goal.weights
    if weights is None:
        return d
    weighted = cache.digest("weighted decomposition", g.geometry, repr(weights.tolist()))
    return cache.shared.get(weighted, lambda: d.weighted(weights), _size)


def _size(d: Decomposition) -> int:
    return cache.shallow(d, d.matrices)


def rows(m: np.ndarray) -> list[list[float]]:
    """A matrix as a JSON list of rows."""
    return np.asarray(m, dtype=float).tolist()


@dataclass(frozen=True)
class AnalysisBlock:
    """The ``analysis`` block of a grasp's results: what depends on the geometry alone is set
    once (per compiled grasp), the load's part and the bases per result."""

    d: Decomposition
    fixed: dict[str, Any]  # every key in the block's order; the per-result ones are None here

    def block(self, unbalanced: list[float], bases: bool) -> dict[str, Any]:
        """The block for a load whose part outside R(G) is ``unbalanced`` [N, N·m], a list the
        block keeps (``bases``: include ``E`` and ``P``, which grow as l², else null). Its other
        lists are copies: the caller's own."""
        out = self.fixed.copy()
        if bases:
            out["E"], out["P"] = rows(self.d.reported.E), rows(self.d.reported.P)
            out["fiber"] = rows(chop(self.d.fiber, 1e-12))
        out["unresisted_object_motions"] = [r.copy() for r in out["unresisted_object_motions"]]
        out["load_balanced"] = not any(unbalanced)
        out["unbalanced_load"] = unbalanced
        out["joint_names"] = list(out["joint_names"])
        return out


def analysis(d: Decomposition, joint_names: tuple[str, ...]) -> AnalysisBlock:
    """The :class:`AnalysisBlock` of a decomposed grasp."""
    l, q = d.matrices.J.shape
    fixed = {
        "l": l,
        "q": q,
        "rank_G": d.rank_G,
        "h": d.h,
        "e": d.e,
        "p": d.p,
        "E": None,
        "P": None,
        "joint_redundancy": d.fiber.shape[1],
        "fiber": None,
        "rank_tolerance": d.tolerance,
        "length_scale": d.matrices.length_scale,
        "unresisted_object_motions": rows(d.reported_unresisted.T),
        "load_balanced": None,
        "unbalanced_load": None,
        "joint_names": list(joint_names),
    }
    return AnalysisBlock(d, fixed)


def analysis_of(d: Decomposition, g: Grasp, unbalanced: np.ndarray | None = None, bases: bool = True) -> dict[str, Any]:
    """The ``analysis`` block of a result (``unbalanced``: the load's part outside R(G), if known,
    else the grasp's load's; ``bases``: include ``E`` and ``P``, which grow as l², else null)."""
    if unbalanced is None:
        unbalanced = d.unbalanced_load(g.load)
    return analysis(d, g.joint_names).block(unbalanced.tolist(), bases)
