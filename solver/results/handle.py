"""A compiled grasp for control loops and load sweeps: ``compile(spec)``, then ``solve(load=…)``.

A planner or controller re-solves one grasp for each new load or each new
measurement of the contact forces. The handle validates the spec and builds
its decomposition and cone program once; each ``solve`` then only checks its
two arguments, updates the set-up Clarabel solver (``q`` and ``b``) and
assembles the result, which equals ``solve(spec with that load and those
forces)`` (docs/results.md). The handle owns its compiled program: it is not
subject to the shared cache's evictions.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ..kinematics.grasp import grasp_of
from ..kinematics.resolve import parse_spec
from ..linalg import Array
from ..model.errors import SpecError
from ..model.schema import Load
from ..model.spec import GraspSpec
from .compiled import CompiledGrasp, build
from .solve import Arrays, Call, solve_arrays_compiled, solve_compiled


def _numbers(given: Any, count: int, field: str, what: str) -> list[float]:
    """``given`` as ``count`` floats, each finite and within ±1e9 (the spec's bound), or a
    :class:`SpecError` on ``field`` that says ``what`` to give."""
    try:  # a string is iterable too, and "123456" is no six numbers
        if isinstance(given, np.ndarray):  # its tolist() is Python floats: float() is then a no-op
            given = given.tolist() if given.ndim == 1 else []
        values = [] if isinstance(given, str | bytes) else [float(x) for x in given]
    except (TypeError, ValueError):
        values = []
    # one chained comparison per number: NaN and ±inf fail it
    if len(values) != count or not all(-1e9 <= x <= 1e9 for x in values):
        raise SpecError([(field, what)])
    return values


def _wrench(load: Any) -> np.ndarray:
    """A load given as a 6-vector ``(force, moment)`` [N, N·m] or as ``{"force", "moment"}``, as an array."""
    if isinstance(load, Load | dict):
        given = load if isinstance(load, Load) else Load.model_validate(load)
        return np.array([*given.force, *given.moment])
    return np.array(_numbers(load, 6, "load", "give six finite numbers (force [N], moment [N·m]) or {force, moment}"))


class CompiledHandle:
    """``solve(load=…, current_forces=…)`` on one grasp, without re-validating or re-building it."""

    def __init__(self, spec: GraspSpec | dict[str, Any] | str | bytes, subspace: str = "active", bases: bool = False):
        self.spec = parse_spec(spec)
        self.subspace = subspace
        self.bases = bases
        self._grasp = grasp_of(self.spec)
        self.compiled: CompiledGrasp = build(self._grasp, subspace)

    def solve(
        self, load: Any = None, current_forces: Sequence[float] | Array | None = None, gradients: bool = False
    ) -> dict[str, Any]:
        """The result for this load (default: the spec's) and current forces [N, N·m] (default: the
        spec's); ``gradients``: with the objective's derivative (:func:`~.solve.solve`'s)."""
        start = time.perf_counter()
        asked = self.spec if gradients else None
        if load is None and current_forces is None:
            return solve_compiled(self._grasp, self.compiled, self.bases, start, gradients=asked)
        # the call's data travel as arrays: a problem stated afresh (another backend, the
        # infeasibility diagnosis) takes the numeric grasp at them, never a spec copy
        call = self._call(load, current_forces)
        return solve_compiled(self._grasp, self.compiled, self.bases, start, call, gradients=asked)

    def solve_arrays(self, load: Any = None, current_forces: Sequence[float] | Array | None = None) -> Arrays:
        """:meth:`solve`'s ``t``, ``Δq``, margin, status and holds as arrays and scalars, for a
        control loop that wants the numbers and not the result's dicts (:class:`Arrays`)."""
        return solve_arrays_compiled(self._grasp, self.compiled, self._call(load, current_forces))

    def _call(self, load: Any, current_forces: Sequence[float] | Array | None) -> Call:
        """This call's load and current forces, checked (defaults: the spec's)."""
        w = self._grasp.load if load is None else _wrench(load)
        forces = self._grasp.current_forces
        if current_forces is not None:
            l = self.spec.l
            given = _numbers(current_forces, l, "current_forces", f"give {l} finite numbers (l, in the order of t)")
            forces = np.array(given)
        return Call(w, forces)

    def solve_many(self, loads: Iterable[Any]) -> list[dict[str, Any]]:
        """One result per load, in order (a sweep: the same grasp under each wrench)."""
        return [self.solve(load=w) for w in loads]


def compile(  # noqa: A001 - the name the API promises: graspopt.solver.compile(spec)
    spec: GraspSpec | dict[str, Any] | str | bytes, subspace: str = "active", bases: bool = False
) -> CompiledHandle:
    """Validate and compile a grasp once, for many solves (see the module docstring)."""
    return CompiledHandle(spec, subspace, bases)
