"""Minimum friction (docs/quality.md, minimum friction): the smallest scale ``κ`` of every
contact's friction coefficient (``μ_i → κ μ_i``, torsional ``γ_i`` unchanged) at which the
load is held, every margin ``≥ m`` and every limit met.

Feasibility is monotone in ``κ`` (a wider cone admits every force a narrower one
does), so a bisection on ``κ`` finds it: each step is one feasibility program
over ``y`` (Clarabel, no objective). The answer ``κ*`` is the feasible end of the
last bracket, within ``tolerance`` (relative) of the true value.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..model.spec import GraspSpec
from ..optimisation.backends.clarabel_ import solve_program
from ..optimisation.problem import build_problem
from ..optimisation.program import cone_program
from ..subspaces.decomposition import Decomposition

#: Relative tolerance of κ* by default [-].
TOLERANCE = 1e-4

#: Scales above this are not tried: a load that needs more friction than 2¹⁰ times the given is not held.
MAX_SCALE = 1024.0


@dataclass(frozen=True)
class MinFriction:
    scale: float | None  # κ* [-]; None when no scale up to MAX_SCALE holds the load
    steps: int  # feasibility programs solved
    reason: str | None = None  # why there is no κ*


def scaled(spec: GraspSpec, kappa: float) -> GraspSpec:
    """The spec with every friction coefficient μ multiplied by ``kappa`` (γ kept)."""
    contacts = [
        c.model_copy(update={"friction": kappa * c.friction}) if c.friction is not None else c for c in spec.contacts
    ]
    return spec.model_copy(update={"contacts": contacts})


def held(spec: GraspSpec, d: Decomposition, subspace: str) -> bool:
    """Whether some ``y`` holds the spec's load with every margin ≥ m and every limit met."""
    problem = dataclasses.replace(build_problem(spec, d, subspace), kind="min_change")
    program = cone_program(problem)
    feasibility = dataclasses.replace(program, P=None, q=np.zeros_like(program.q), offset=0.0)
    return solve_program(feasibility).status == "optimal"


def min_friction(spec: GraspSpec, d: Decomposition, subspace: str, tolerance: float = TOLERANCE) -> MinFriction:
    """``κ*`` by bisection: 0 if the load is held without friction, None if not by ``MAX_SCALE``."""
    if d.unbalanced_load(spec.wrench()).any():  # the programs project it away: say so instead
        return MinFriction(None, 0, "the load has a component no contact can balance, whatever the friction")
    steps = 0

    def ok(kappa: float) -> bool:
        nonlocal steps
        steps += 1
        return held(scaled(spec, kappa), d, subspace)

    if ok(0.0):
        return MinFriction(0.0, steps)
    lo, hi = 0.0, 1.0
    while not ok(hi):
        if hi >= MAX_SCALE:
            reason = f"no friction up to {MAX_SCALE:g} times the given holds the load (a limit or a pull blocks it)"
            return MinFriction(None, steps, reason)
        lo, hi = hi, 2.0 * hi
    while hi - lo > tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return MinFriction(hi, steps)
