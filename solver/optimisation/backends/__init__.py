"""Solver backends, one module each behind one signature::

    solve(problem: GraspProblem) -> Solution

``clarabel`` (default, the fast path: the problem's cone program, ``problem.program``),
``cvxpy`` (the readable reference formulation, from the problem's terms), and qpsolvers'
linear solvers for the pyramid model (``osqp``, ``highs``, ``scs``, ``qpsolvers-clarabel``).
A backend that is not installed is a clear :class:`SolverNotFound`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ...linalg import Array
from ...model.errors import SolverNotFound

if TYPE_CHECKING:  # a backend module imports the problem; the registry needs only its name
    from ..problem import GraspProblem

STATUSES = ("optimal", "infeasible", "unbounded", "solver_error")


@dataclass(frozen=True)
class Solution:
    """What a backend found.

    Attributes
    ----------
    status : one of :data:`STATUSES`.
    y : (e,) active coordinates, None when nothing was found.
    value : the objective in its own sense: the worst margin [N] for
        ``max_margin`` (maximised), else the minimised value.
    iterations, solve_time : the solver's own count and time [s].
    raw_status : the solver's own word for how it ended.
    raw : Clarabel's own solution (its ``x``, ``s`` and ``z``, in the solved program's
        coordinates), read only for the objective's derivative; None from other backends.
    """

    status: str
    y: Array | None
    value: float | None
    iterations: int | None
    solve_time: float
    backend: str
    raw_status: str
    raw: Any = field(default=None, repr=False, compare=False)


Backend = Callable[["GraspProblem"], Solution]

#: name → (module, extra keyword arguments)
_REGISTRY: dict[str, tuple[str, dict[str, str]]] = {
    "clarabel": ("clarabel_", {}),
    "cvxpy": ("cvxpy_", {}),
    "osqp": ("qpsolvers_", {"solver": "osqp"}),
    "highs": ("qpsolvers_", {"solver": "highs"}),
    "scs": ("qpsolvers_", {"solver": "scs"}),
    "qpsolvers-clarabel": ("qpsolvers_", {"solver": "clarabel"}),
}

#: The backends there are (the spec's KNOWN_SOLVERS, which tests/test_solve.py holds to these).
NAMES = tuple(_REGISTRY)


def backend(name: str) -> Backend:
    """The backend called ``name``; :class:`SolverNotFound` if unknown or not installed."""
    if name not in _REGISTRY:
        raise SolverNotFound(f"unknown solver {name!r}; known: {', '.join(_REGISTRY)}")
    module, kwargs = _REGISTRY[name]
    try:
        mod = importlib.import_module(f"{__name__}.{module}")
    except ImportError as exc:
        raise SolverNotFound(f"solver {name!r} is not installed ({exc.name}): pip install {exc.name}") from None
    fn = mod.solve
    return (lambda p: fn(p, **kwargs)) if kwargs else fn
