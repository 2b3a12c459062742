"""What a solve can reuse: everything that depends on geometry, limits and objective only.

A planner re-solves the same grasp with a new load or new measured forces
many times a second. Those change only ``t0`` and ``y0``; the decomposition,
the cone program's matrix and a set-up Clarabel solver are built once per
:class:`CompiledGrasp` and kept in the shared cache (:mod:`solver.cache`).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import cache
from ..model.spec import GraspSpec
from ..results.readout import Readout, readout
from ..subspaces.analysis import NOT_GEOMETRY, decomposition_of, geometry_of
from ..subspaces.decomposition import Decomposition
from .backends.clarabel_ import PersistentSolver
from .problem import build_problem, subspace_basis
from .program import parametric_program

#: Spec fields that vary between calls on the same grasp: not part of the key.
PER_CALL_FIELDS = {"name", "description", "load", "current_forces", "solver"}

#: Spec fields besides the geometry that shape the program (limits, objective, friction model).
PROGRAM_FIELDS = NOT_GEOMETRY - PER_CALL_FIELDS


@dataclass(frozen=True)
class CompiledGrasp:
    """A grasp's decomposition, its set-up fast-path solver and the maps that read a result off."""

    decomposition: Decomposition
    subspace: str
    clarabel: PersistentSolver
    readout: Readout


def compiled_of(spec: GraspSpec, subspace: str = "active") -> CompiledGrasp:
    """The compiled grasp of a validated spec, reused when only the load or the forces change."""
    # the geometry's JSON, the larger part, is written once for both keys
    geometry = geometry_of(spec)
    key = cache.digest("compiled", subspace, geometry, spec.model_dump_json(include=PROGRAM_FIELDS))
    return cache.shared.get(key, lambda: build(spec, subspace, geometry), _size)


def build(spec: GraspSpec, subspace: str = "active", geometry: str | None = None) -> CompiledGrasp:
    """Decompose a validated spec and set its fast-path solver up (uncached but for the
    decomposition; ``geometry``: :func:`geometry_of` the spec, when at hand)."""
    d = decomposition_of(spec, geometry)
    parametric = parametric_program(build_problem(spec, d, subspace, parametric=True))
    basis = subspace_basis(d, subspace)
    return CompiledGrasp(d, subspace, PersistentSolver(parametric), readout(d, basis, subspace == "active"))


def _size(c: CompiledGrasp) -> int:
    """Its arrays, and as much again for the set-up Clarabel solver's factorisation."""
    p = c.clarabel.parametric
    return cache.shallow(c.decomposition, c.decomposition.matrices, c.readout) + 2 * cache.shallow(p, p.program)
