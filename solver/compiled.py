"""What a solve can reuse: everything that depends on geometry, limits and objective only.

A planner re-solves the same grasp with a new load or new measured forces
many times a second. Those change only ``t0`` and ``y0``; the decomposition,
the cone program's matrix and a set-up Clarabel solver are built once per
:class:`CompiledGrasp` and kept in the shared cache (:mod:`solver.cache`).
"""

from __future__ import annotations

from dataclasses import dataclass

from . import cache
from .analysis import decomposition_of
from .backends.clarabel_ import PersistentSolver
from .decomposition import Decomposition
from .problem import build_problem
from .program import parametric_program
from .spec import GraspSpec

#: Spec fields that vary between calls on the same grasp: not part of the key.
PER_CALL_FIELDS = {"name", "description", "load", "current_forces", "solver"}


@dataclass(frozen=True)
class CompiledGrasp:
    """A grasp's decomposition and its set-up fast-path solver."""

    decomposition: Decomposition
    subspace: str
    clarabel: PersistentSolver


def compiled_of(spec: GraspSpec, subspace: str = "active") -> CompiledGrasp:
    """The compiled grasp of a validated spec, reused when only the load or the forces change."""
    key = cache.digest("compiled", subspace, spec.model_dump_json(exclude=PER_CALL_FIELDS))
    return cache.shared.get(key, lambda: build(spec, subspace), _size)


def build(spec: GraspSpec, subspace: str = "active") -> CompiledGrasp:
    """Decompose a validated spec and set its fast-path solver up (uncached)."""
    d = decomposition_of(spec)
    parametric = parametric_program(build_problem(spec, d, subspace, parametric=True))
    return CompiledGrasp(d, subspace, PersistentSolver(parametric))


def _size(c: CompiledGrasp) -> int:
    """Its arrays, and as much again for the set-up Clarabel solver's factorisation."""
    return cache.nbytes(c.decomposition) + 2 * cache.nbytes(c.clarabel.parametric)
