"""``analyse``: the subspaces of a grasp, cached by geometry (docs/results.md, ``analysis``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import cache
from ..kinematics.matrices import grasp_matrices
from ..kinematics.resolve import parse_spec
from ..linalg import chop
from ..model.errors import SolverError
from ..model.spec import GraspSpec
from .decomposition import Decomposition, decompose

#: Spec fields that do not change G, J, K (so not the decomposition). Listed by
#: exclusion: a field added later counts as geometry until said otherwise.
NOT_GEOMETRY = {"name", "description", "load", "current_forces", "limits", "objective", "friction_model", "solver"}


def geometry_of(spec: GraspSpec) -> str:
    """The spec's geometry as JSON text: what keys its decomposition."""
    return spec.model_dump_json(exclude=NOT_GEOMETRY)


def decomposition_of(spec: GraspSpec, geometry: str | None = None) -> Decomposition:
    """The decomposition of a validated spec, reused when the geometry repeats (``geometry``:
    :func:`geometry_of` the spec, when the caller has it already), its ``Δq`` maps in the metric of
    ``objective.joint_weights`` when given."""
    geometry = geometry_of(spec) if geometry is None else geometry
    key = cache.digest("decomposition", geometry)
    d = cache.shared.get(key, lambda: decompose(grasp_matrices(spec), spec.rank_tolerance), _size)
    weights = spec.objective.joint_weights
    if weights is None:
        return d
    weighted = cache.digest("weighted decomposition", geometry, repr(weights))
    return cache.shared.get(weighted, lambda: d.weighted(np.asarray(weights)), _size)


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


def analysis(d: Decomposition, spec: GraspSpec) -> AnalysisBlock:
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
        "unresisted_object_motions": rows(d.reported.unresisted.T),
        "load_balanced": None,
        "unbalanced_load": None,
        "joint_names": spec.joint_names,
    }
    return AnalysisBlock(d, fixed)


def analysis_of(
    d: Decomposition, spec: GraspSpec, unbalanced: np.ndarray | None = None, bases: bool = True
) -> dict[str, Any]:
    """The ``analysis`` block of a result (``unbalanced``: the load's part outside R(G), if known;
    ``bases``: include ``E`` and ``P``, which grow as l², else null)."""
    if unbalanced is None:
        unbalanced = d.unbalanced_load(spec.wrench())
    return analysis(d, spec).block(unbalanced.tolist(), bases)


def analyse(spec: GraspSpec | dict[str, Any] | str | bytes) -> dict[str, Any]:
    """Analyse a grasp: ``l, q, rank_G, h, e, p, E, P`` and more (see docs/results.md).

    Raises
    ------
    SpecError
        When the spec is malformed, naming the field.
    """
    s = parse_spec(spec)
    try:
        return analysis_of(decomposition_of(s), s)
    except np.linalg.LinAlgError as exc:
        raise SolverError(f"numerical failure: {exc}; check the spec's scales", field="spec") from exc
