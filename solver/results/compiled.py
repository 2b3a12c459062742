"""What a solve can reuse: everything that depends on geometry, limits and objective only.

A planner re-solves the same grasp with a new load or new measured forces
many times a second. Those change only ``t0`` and ``y0``; the decomposition,
the cone program's matrix and a set-up Clarabel solver are built once per
:class:`CompiledGrasp` and kept in the shared cache (:mod:`solver.cache`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import cache
from ..kinematics.grasp import Grasp
from ..linalg import Array
from ..model.incremental import Known
from ..optimisation.assembly import fiber_rows_of, parametric_of
from ..optimisation.backends.clarabel_ import PersistentSolver
from ..optimisation.cone import in_coordinates
from ..optimisation.least_motion import FiberRows
from ..optimisation.problem import fiber_width, parameters_of, subspace_basis, theta_of
from ..subspaces.analysis import AnalysisBlock, analysis, decomposition_of
from ..subspaces.decomposition import Decomposition
from .readout import Readout, readout
from .validity import ValidityThresholds, validity


@dataclass(frozen=True)
class CompiledGrasp:
    """A grasp's decomposition, its set-up fast-path solver, and what reads a result off (the maps
    and the contacts' names, the validity check, the fixed part of the analysis)."""

    decomposition: Decomposition
    subspace: str
    clarabel: PersistentSolver
    readout: Readout
    validity: ValidityThresholds
    analysis: AnalysisBlock
    checks: tuple[dict[str, Any], ...]  # the spec's physical sanity (solver/kinematics/plausibility.py)
    load_map: Array  # (l + e + 6, 6): θ of a load without current forces (see theta)
    fiber: FiberRows | None = None  # where a displacement is bounded: the program's z, r of them
    # what some calls make once and keep (the gradients' linear map of the geometry), by name
    memo: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def fiber_width(self) -> int:
        """``r``: the fiber's coordinates among the program's variables (0: none)."""
        return 0 if self.fiber is None else self.fiber.F_z.shape[1]

    def theta(self, w: Array, forces: Array | list[float] | None) -> Array:
        """The program's parameters ``θ = (t0, y0, u_w)`` [N, N·m; -; m, rad] for the load ``w``
        [N, N·m] and current forces (None: none): :func:`.problem.theta_of`. Without forces they
        are linear in ``w``, and one product with their map gives the same numbers (row for row
        the same sums)."""
        return self.load_map @ w if forces is None else _theta(self.decomposition, self.subspace, w, forces)


def _theta(d: Decomposition, subspace: str, w: Array, forces: Array | list[float] | None) -> Array:
    return np.concatenate(theta_of(d, subspace, w, forces))


def _load_map(d: Decomposition, subspace: str) -> Array:
    """θ's map over the load without current forces: ``(−G_K^+, 0, (G K G^T)^+)`` (zero rows of ``u_w``
    in the internal subspace), which is what :func:`_theta` gives at each unit load, column by column
    (``load_displacement``'s round-off cut is relative to each entry there, so it keeps them all)."""
    y0 = np.zeros((len(parameters_of(d, subspace, np.zeros(6), None)[1]), 6))
    u_w = np.zeros((6, 6)) if subspace == "internal" else d.load_to_object
    return np.vstack([-d.GK_pinv, y0, u_w])


def compiled_of(g: Grasp, subspace: str = "active", known: Known | None = None) -> CompiledGrasp:
    """The compiled grasp of a numeric grasp, reused when only the load or the forces change
    (``known``: the remembered validation of the spec ``g`` is of, which keeps its key)."""
    key = known.keys.get(subspace) if known is not None else None
    if key is None:  # the numeric grasp's keys, written once per spec
        key = cache.digest("compiled", subspace, g.geometry, g.program)
        if known is not None:
            known.keys[subspace] = key
    return cache.shared.get(key, lambda: build(g, subspace), _size)


def build(g: Grasp, subspace: str = "active") -> CompiledGrasp:
    """Decompose a numeric grasp and set its fast-path solver up (uncached but for the
    decomposition)."""
    d = decomposition_of(g)
    r = fiber_width(g, d, subspace)
    parametric, rows = parametric_of(g, d, subspace), None
    if r:  # the program also moves along the fiber: with the z-QP's rows, and solved over
        # x' = M_q y + N z = Δq + M_q y0, whose displacement boxes are unit rows
        rows = fiber_rows_of(parametric, r)
        parametric = in_coordinates(parametric, np.hstack([d.active_to_joints, d.fiber]))
    basis = subspace_basis(d, subspace)
    m = d.matrices
    load_map = _load_map(d, subspace)
    return CompiledGrasp(
        d,
        subspace,
        PersistentSolver(parametric),
        readout(d, basis, subspace == "active", list(g.contact_names), r),
        validity(g, m.length_scale, m.servo_compliance is not None),
        analysis(d, g.joint_names),
        tuple(g.checks(m)),
        np.ascontiguousarray(load_map),
        rows,
    )


def _size(c: CompiledGrasp) -> int:
    """Its arrays, and as much again for the set-up Clarabel solver's factorisation."""
    p = c.clarabel.parametric
    fiber = 0 if c.fiber is None else cache.shallow(c.fiber)
    return (
        cache.shallow(c.decomposition, c.decomposition.matrices)
        + c.readout.nbytes
        + c.load_map.nbytes
        + 2 * cache.shallow(p, p.program)
        + fiber
    )
