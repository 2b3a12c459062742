"""The derivative of a direction's capacity by the grasp's numbers (docs/quality.md, gradients).

The capacity program is the solve's rows at ``θ = θ0 + λ θ_d``, maximising ``λ``: over the
physical quantities, ``max λ`` with ``t = t_c + K (J Δq − Gᵀ Δu)``, ``G t + w0 + λ d = 0`` and the
limits. The same adjoints as a solve's hold (solver/results/adjoints.py), with no objective term
in ``t`` and the value ``λ = −p``: the load's derivative is ``−ν``, the current forces' ``λ_eq``
(the lifted program's multipliers), and the geometry's the same map's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..kinematics.grasp import grasp_of
from ..linalg import Array
from ..model.spec import GraspSpec
from ..optimisation.cone import ConeProgram, ParametricProgram
from ..results.adjoints import Lifted, equalities
from ..results.compiled import CompiledGrasp
from ..results.gradients import Solved, differentiated, sensitivity
from .capacity import Capacity, CapacityProgram


def capacity_gradients(
    spec: GraspSpec, compiled: CompiledGrasp, program: CapacityProgram, c: Capacity,
    base: tuple[Array, Array, Array], direction: tuple[Array, Array], scaled: Array | None,
) -> dict[str, Any]:  # fmt: skip
    """The gradients block of one direction's capacity ``c`` (solved, with its raw answer):
    ``base`` the parameters ``(t0, y0, u0)``, ``direction`` its ``(t_d, u_d)``; ``scaled`` the
    direction ``d`` [N, N·m] where its moments are ``L`` times a unit (axes, samples), else None."""
    assert c.x is not None and c.s is not None and c.column is not None
    (t0, y0, u0), (t_d, u_d) = base, direction
    lam = float(c.x[-1])
    theta = np.concatenate([t0 + lam * t_d, y0, u0 + lam * u_d])
    lifted = _lifted(compiled, program)
    pull = None
    if scaled is not None and scaled[3:].any():  # d's moments L u: d p / d L = λ νᵀ ∂d/∂L, ∂d/∂L = (0, d_m / L)
        L = compiled.decomposition.matrices.length_scale
        by_L = np.concatenate([np.zeros(3), scaled[3:] / L])

        def pull(z: Array) -> float:
            return lam * float(equalities(lifted, np.zeros(len(t0)), z)[1] @ by_L)

    solved = Solved(lifted, _program(program, c.column[:-1]), theta, c.x, c.s, c.x[:-1], "max_margin",
                    grasp_of(spec).current_forces, length_pull=pull)  # fmt: skip

    def loads(move: str, v: Array) -> Array:
        if move == "face":  # a move along the face moves no multiplier
            return np.zeros(6 + (0 if solved.forces is None else len(t0)))
        eq, nu = equalities(lifted, np.zeros(len(t0)), v)
        return np.concatenate([-nu] + ([] if solved.forces is None else [eq]))

    return differentiated(spec, solved, loads, lambda: program.problem, sensitivity(spec, compiled))


def _lifted(compiled: CompiledGrasp, program: CapacityProgram) -> Lifted:
    """The capacity program's rows as the adjoints read them: λ ≥ 0 last, in no limit's name."""
    made = compiled.memo.get("capacity lifted")
    if made is None:
        A_t = np.hstack([program.A_t, program.A_y0, program.A_u])
        n = A_t.shape[1]
        A_t = np.vstack([A_t, np.zeros((1, n))])
        rows = ConeProgram(None, np.zeros(1), np.zeros((len(A_t), 1)), np.zeros(len(A_t)), (), 1,
                           row_labels=(*program.labels, ("lambda", -1, 0)))  # fmt: skip
        made = Lifted(compiled.decomposition, ParametricProgram(rows, A_t, np.zeros((1, n)), np.zeros(n),
                      np.zeros((n, n))), compiled.subspace, compiled.fiber_width, True, {})  # fmt: skip
        compiled.memo["capacity lifted"] = made
    return made


def _program(program: CapacityProgram, column: Array) -> ParametricProgram:
    """The capacity program as solved, over ``(y, z, λ)``: ``max λ``, λ ≥ 0 last."""
    rows, e = program.A_y.shape
    A = np.vstack([np.hstack([program.A_y, column[:, None]]), np.r_[np.zeros(e), -1.0][None]])
    q = np.r_[np.zeros(e), -1.0]
    cones = (*program.cones, ("nonneg", 1))
    prog = ConeProgram(None, q, A, np.zeros(rows + 1), cones, e, row_labels=(*program.labels, ("lambda", -1, 0)))
    width = program.A_t.shape[1] + program.A_y0.shape[1] + 6
    return ParametricProgram(prog, np.zeros((rows + 1, width)), np.zeros((e + 1, width)), np.zeros(width),
                             np.zeros((width, width)))  # fmt: skip
