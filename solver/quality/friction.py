"""Minimum friction (docs/quality.md, minimum friction): the smallest scale ``κ`` of every
contact's friction at which the load is held, every margin ``≥ m`` and every limit met.

``κ`` scales a contact's friction in every component: ``μ → κ μ`` and, for a soft finger,
``γ → κ γ`` (its torsional friction comes from the same Coulomb friction over the patch). So a
soft finger's cone ``‖(f_t, (μ/γ) m_n)‖ ≤ κ μ f_n − m`` keeps its shape and only its
right-hand side scales, and ``κ = 0`` is frictionless in every component: no tangential force
and no torsion. (Keeping ``γ`` would leave the torsion bound ``|m_n| ≤ γ f_n`` for every
``κ > 0`` and no bound at all at ``κ = 0``.)

Feasibility is monotone in ``κ ≥ 0`` (a wider cone admits every force a narrower one does),
so ``κ*``, the infimum of the ``κ`` that hold, is found by bisection: each step is one
feasibility program over ``y`` (Clarabel, no objective). The answer is the feasible end of the
last bracket, within ``tolerance`` (relative) of ``κ*``. Where every ``κ > 0`` holds but
``κ = 0`` does not (a pinch with no normal-force bound squeezes harder as friction falls),
``κ*`` is 0 but not attained: the search stops at ``MIN_SCALE``, answers it as an upper bound,
and says so.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..kinematics.grasp import grasp_of
from ..linalg import Array
from ..model.spec import GraspSpec
from ..optimisation.assembly import parametric_of
from ..optimisation.backends.clarabel_ import solve_program
from ..optimisation.cone import ParametricProgram
from ..optimisation.problem import theta_of
from ..subspaces.decomposition import Decomposition

#: Relative tolerance of κ* by default [-].
TOLERANCE = 1e-4

#: Scales above this are not tried: a load that needs more friction than 2¹⁰ times the given is not held.
MAX_SCALE = 1024.0

#: Scales below this are not tried: a grasp held there (not at 0) squeezes about 2¹⁰ times as hard as
#: at κ = 1, and further down the answer would be the solver's accuracy on such forces, not the grasp's.
MIN_SCALE = 2.0**-10


@dataclass(frozen=True)
class MinFriction:
    scale: float | None  # κ* [-]; None when no scale up to MAX_SCALE holds the load
    steps: int  # feasibility programs solved
    reason: str | None = None  # why there is no κ*, or why it is only bounded (below MIN_SCALE)


def held(program: ParametricProgram, theta: tuple[Array, Array, Array]) -> bool:
    """Whether some ``y`` meets every margin ``≥ m`` and every limit of ``program`` (the spec's
    ``min_change`` program at one friction scale) at ``θ = (t0, y0, u_w)``."""
    at = program.at(*theta)
    return solve_program(dataclasses.replace(at, P=None, q=np.zeros_like(at.q), offset=0.0)).status == "optimal"


def min_friction(spec: GraspSpec, d: Decomposition, subspace: str, tolerance: float = TOLERANCE) -> MinFriction:
    """``κ*`` by bisection: 0 if the load is held without friction, None if not by ``MAX_SCALE``."""
    g = grasp_of(spec)
    if d.unbalanced_load(g.load).any():  # the programs project it away: say so instead
        return MinFriction(None, 0, "the load has a component no contact can balance, whatever the friction")
    theta = theta_of(d, subspace, g.load, g.current_forces)
    required = ("min_change", g.goal.margin)  # μ and γ scale alike: μ/γ is kept
    steps = 0

    def ok(kappa: float) -> bool:
        nonlocal steps
        steps += 1
        return held(parametric_of(g, d, subspace, required, kappa), theta)

    if ok(0.0):
        return MinFriction(0.0, steps)
    lo, hi = 0.0, 1.0
    while not ok(hi):
        if hi >= MAX_SCALE:
            reason = f"no friction up to {MAX_SCALE:g} times the given holds the load (a limit or a pull blocks it)"
            return MinFriction(None, steps, reason)
        lo, hi = hi, 2.0 * hi
    while lo == 0.0 and hi > MIN_SCALE:  # down by halves first: the bracket's relative width needs lo > 0
        lo, hi = (0.0, 0.5 * hi) if ok(0.5 * hi) else (0.5 * hi, hi)
    if lo == 0.0:
        reason = (
            f"held at every scale down to {hi:.3g} (the smallest tried) but not without friction: "
            "less friction is met by squeezing harder, so the scale is an upper bound"
        )
        return MinFriction(hi, steps, reason)
    while hi - lo > tolerance * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return MinFriction(hi, steps)
