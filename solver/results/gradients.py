"""The derivative of a solve's objective value with respect to the load and the current forces
(docs/results.md, gradients).

The compiled program is affine in its parameters ``θ = (t0, y0, u_w)`` (:class:`ParametricProgram`)::

    min ½ xᵀP x + q(θ)ᵀx + c(θ)   s.t.  A x + s = b(θ),  s ∈ K
    b = b0 − A_θ θ,   q = q0 + P_θ θ,   c = c0 + ½ θᵀP_θθ θ + q_θ θ

At an optimum with Clarabel's multipliers ``z`` (``P x + q + Aᵀz = 0``) the envelope theorem gives
``dp/dθ = xᵀP_θ + θᵀP_θθ + q_θ + zᵀA_θ``: the solution's own change does not enter, to first
order. ``θ`` is linear in the load ``w`` and in the current forces ``t_c``: ``∂θ/∂w`` is the
compiled grasp's load map ``(−G_K^+, 0, X)``, and ``∂θ/∂t_c = (P Y_P, Y_E, X G)`` in the active
subspace (the preload held, the current ``y`` and the reference state), 0 in the internal one.
``max_margin``'s value is the margin, the program's ``−p``.

The value is differentiable where the multipliers are unique: where the optimum is strictly
complementary (every row's slack and multiplier sum to a point inside its cone: a limit met
exactly with a zero multiplier has a derivative from each side, and none here) and the limits
that bind have independent gradients (else many multipliers fit, and so do many derivatives).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..linalg import Array
from ..optimisation.backends import Solution
from ..optimisation.cone import ConeProgram, ParametricProgram
from ..optimisation.diagnosis import reached
from ..optimisation.problem import GraspProblem
from .compiled import CompiledGrasp

#: A cone's slack plus multiplier within this of its boundary (relative to the larger of the
#: two's size, and 1) is a limit met exactly with no multiplier: no derivative.
STRICT = 1e-7


def gradients(
    compiled: CompiledGrasp, sol: Solution, theta: Array, forces: bool, problem: Callable[[], GraspProblem],
    why_not: str | None,
) -> dict[str, Any]:  # fmt: skip
    """The ``gradients`` block of a result: ``load`` (6,) [N/N, N/(N·m)], ``current_forces`` (l,)
    [N/N, N/(N·m)] where the call has them, ``differentiable`` and, where it is not, ``reason``.
    ``problem`` states the call's problem (to name a degenerate limit); ``why_not``: a reason found
    before (no optimum, an unbalanced load, another backend)."""
    out: dict[str, Any] = {"load": None, "current_forces": None, "differentiable": False, "reason": why_not}
    if why_not is not None:
        return out
    raw, p = sol.raw, compiled.clarabel.parametric
    if sol.backend == "clarabel" and raw is None:  # no variables: nothing is optimised, the value is a constant
        out["reason"] = "the program has no variables"
        return out
    if raw is None or len(raw.x) != len(p.program.q):  # not the compiled program's answer: the widened one's
        out["reason"] = "the answer is the widened problem's (limits met within round-off): no derivative of it"
        return out
    s, z = list(raw.s), list(raw.z)
    row = _weak_row(p.program, s, z)
    if row is not None:
        said = reached(problem(), p.program.row_labels[row])["message"]
        out["reason"] = f"{said} with a zero multiplier: the value has a different derivative on each side"
        return out
    dependent = _dependent_rows(p, s)
    if dependent:
        stated = problem()
        said = _listed([reached(stated, p.program.row_labels[r])["message"] for r in dependent])
        out["reason"] = f"the limits that bind are not independent ({said}): the multipliers are not unique"
        return out
    d_theta = np.asarray(z) @ p.A_t  # the constraints' part, then the objective's where θ enters it
    if p.P_t.any() or p.P_tt.any() or p.q_t.any():
        d_theta = d_theta + np.asarray(raw.x) @ p.P_t + theta @ p.P_tt + p.q_t
    if p.program.margin_index is not None:  # max_margin: the value is the margin, −p
        d_theta = -d_theta
    out["load"] = (d_theta @ compiled.load_map).tolist()
    if forces:
        out["current_forces"] = (d_theta @ forces_map(compiled)).tolist()
    out["differentiable"], out["reason"] = True, None
    return out


def _listed(messages: list[str]) -> str:
    """Each distinct message once, in order."""
    return "; ".join(dict.fromkeys(messages))


def forces_map(compiled: CompiledGrasp) -> Array:
    """``∂θ/∂t_c`` (l + e + 6, l): how ``θ = (t0, y0, u_w)`` moves with the current forces."""
    d = compiled.decomposition
    l = len(d.E)
    if compiled.subspace != "active":  # the internal subspace holds no preload: θ is the load's
        return np.zeros((compiled.load_map.shape[0], l))
    Y_E, Y_P = d.coordinate_maps
    return np.vstack([d.P @ Y_P, Y_E, d.load_to_object @ d.matrices.G])


def _weak_row(program: ConeProgram, s: list[float], z: list[float]) -> int | None:
    """The first row whose cone holds its slack plus multiplier on the boundary: a limit met
    exactly with a zero multiplier (one-sided derivatives); None if there is none. On Python
    floats: the cones are a few numbers each, where numpy's calls cost more than the sums."""
    start = 0
    for kind, dim in program.cones:
        block_s, block_z = s[start : start + dim], z[start : start + dim]
        u = [a + b for a, b in zip(block_s, block_z, strict=True)]
        tol = STRICT * max(1.0, *map(abs, block_s), *map(abs, block_z))
        if kind == "nonneg":
            for i, v in enumerate(u):
                if v <= tol:
                    return start + i
        elif u[0] - math.hypot(*u[1:]) <= tol:  # a second-order cone: u0 > |u1|
            return start
        start += dim
    return None


def _dependent_rows(p: ParametricProgram, s: list[float]) -> list[int]:
    """The rows of the limits that bind at the optimum, when their gradients in ``x`` are not
    independent (then the multipliers are not unique, and neither is the derivative); [] when
    they are. A nonnegative row binds where its slack is 0; a second-order cone where its slack is
    on the boundary (one gradient, the boundary's normal) or at its vertex (the span of its rows,
    as equalities). A row that does not move with ``x`` limits the parameters alone, and no ``x``."""
    program = p.program
    A, flat, cone_rows, grads, start = program.A, [], [], [], 0
    tol = STRICT * max(1.0, *map(abs, s))
    for k, (kind, dim) in enumerate(program.cones):
        block = s[start : start + dim]
        if kind == "nonneg":
            flat += [start + i for i, v in enumerate(block) if v <= tol]
        elif math.hypot(*block) <= tol:  # the vertex: the span of the cone's rows binds, as equalities
            span = p.cone_row_spaces[k]
            cone_rows += [start] * len(span)
            grads += list(span)
        elif block[0] - math.hypot(*block[1:]) <= tol:  # on its boundary: the boundary's normal
            tangential = np.asarray(block[1:]) / math.hypot(*block[1:])
            cone_rows.append(start)
            grads.append(A[start] - tangential @ A[start + 1 : start + dim])
        start += dim
    G = np.vstack([A[flat], *grads]) if grads else A[flat]
    moving = np.abs(G).max(axis=1, initial=0.0) > 0.0
    if int(moving.sum()) < 2:
        return []
    G = G[moving]
    G = G / np.linalg.norm(G, axis=1, keepdims=True)
    singular = np.linalg.svd(G, compute_uv=False)
    if int((singular > 1e-9 * singular[0]).sum()) == len(G):
        return []
    return sorted({r for r, keep in zip(flat + cone_rows, moving, strict=True) if keep})  # in the program's order
