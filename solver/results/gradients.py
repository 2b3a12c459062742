"""The derivative of a solve's objective value with respect to the load, the current forces and
the geometry (docs/results.md, gradients).

The compiled program is affine in its parameters ``θ = (t0, y0, u_w)`` (:class:`ParametricProgram`)::

    min ½ xᵀP x + q(θ)ᵀx + c(θ)   s.t.  A x + s = b(θ),  s ∈ K
    b = b0 − A_θ θ,   q = q0 + P_θ θ,   c = c0 + ½ θᵀP_θθ θ + q_θ θ

At an optimum with Clarabel's multipliers ``z`` (``P x + q + Aᵀz = 0``) the envelope theorem gives
``dp/dθ = xᵀP_θ + θᵀP_θθ + q_θ + zᵀA_θ``: the solution's own change does not enter, to first
order. ``θ`` is linear in the load ``w`` and in the current forces ``t_c``: ``∂θ/∂w`` is the
compiled grasp's load map ``(−G_K^+, 0, X)``, and ``∂θ/∂t_c = (P Y_P, Y_E, X G)`` in the active
subspace (the preload held, the current ``y`` and the reference state), 0 in the internal one.
``max_margin``'s value is the margin, the program's ``−p``. The geometry's derivatives are the
same theorem on the physical program (solver/results/adjoints.py).

A derivative is read off where it does not depend on which multipliers or which optimum are
taken (solver/optimisation/uniqueness.py): the optimum must be strictly complementary (a limit
met exactly with a zero multiplier has a derivative from each side, and none here), and a number
whose derivative moves along the family of multipliers that fit, or along the optimal face, has a
kink there: it is left null, and the reason says why.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..kinematics.sensitivities import Sensitivity, flat, sensitivity_of, unflattened
from ..linalg import Array
from ..model.spec import GraspSpec
from ..optimisation.backends import Solution
from ..optimisation.cone import ParametricProgram
from ..optimisation.diagnosis import reached
from ..optimisation.problem import GraspProblem
from ..optimisation.uniqueness import binding, optimal_face, polished
from .adjoints import Lifted, Point, adjoints, dual_response, lifted_of, optimum, primal_response, with_length
from .compiled import CompiledGrasp

#: A derivative that moves by more than this (relative to the largest number of the block and of
#: its moves) along a family of multipliers or an optimal face has a kink there.
KINK = 1e-7

_FACE = (
    "the optimum is not unique (the answer can move without changing the value, e.g. at a contact that does "
    "not set it): the value has a kink in the numbers left null"
)


def no_gradients(reason: str | None) -> dict[str, Any]:
    """A gradients block with no numbers: not differentiable, for ``reason`` (None: not yet said)."""
    return {"load": None, "current_forces": None, "contacts": None, "joints": None, "differentiable": False,
            "reason": reason}  # fmt: skip


def gradients(
    spec: GraspSpec, compiled: CompiledGrasp, sol: Solution, theta: Array, forces: Array | None,
    problem: Callable[[], GraspProblem], why_not: str | None,
) -> dict[str, Any]:  # fmt: skip
    """The ``gradients`` block of a result: ``load`` (6,) [N/N, N/(N·m)], ``current_forces`` (l,)
    [N/N, N/(N·m)] where the call has them, ``contacts`` and ``joints`` (the geometry's:
    solver/kinematics/sensitivities.py), ``differentiable`` and, where it is not, ``reason``.
    ``forces``: the call's current forces (None: none); ``problem`` states the call's problem (to
    name a degenerate limit); ``why_not``: a reason found before (no optimum, an unbalanced load,
    another backend)."""
    out = no_gradients(why_not)
    if why_not is not None:
        return out
    raw, p = sol.raw, compiled.clarabel.parametric
    if sol.backend == "clarabel" and raw is None:  # no variables: nothing is optimised, the value is a constant
        out["reason"] = "the program has no variables"
        return out
    if raw is None or len(raw.x) != len(p.program.q):  # not the compiled program's answer: the widened one's
        out["reason"] = "the answer is the widened problem's (limits met within round-off): no derivative of it"
        return out
    obj = spec.objective
    kind = obj.norm if obj.kind == "min_force" else obj.kind
    s, x = np.asarray(raw.s), np.asarray(raw.x)

    def loads(move: str, v: Array) -> Array:
        """The load's and the forces' numbers by the parameters' envelope, of the optimum (``v`` its
        multipliers), of a family's ``ζ`` (``ζᵀA_θ``) or of a move along the optimal face (``v`` the
        step, whose part is its ``P_θ`` term)."""
        if move == "optimum":
            d_theta = v @ p.A_t + x @ p.P_t + theta @ p.P_tt + p.q_t
        else:
            d_theta = v @ p.A_t if move == "family" else v @ p.P_t
        return _theta_numbers(compiled, d_theta, forces)

    internal_change = compiled.subspace == "internal" and kind == "min_change"
    why = "min_change over every internal force: no derivative in the geometry yet" if internal_change else None
    solved = Solved(lifted_of(compiled), p, theta, x, s, np.asarray(sol.y), kind, forces, why)
    return differentiated(spec, solved, loads, problem, sensitivity(spec, compiled))


@dataclass(frozen=True)
class Solved:
    """One optimum to differentiate: the program as the adjoints read it (``lifted``) and as it was
    solved (``program``, in its stated coordinates), ``θ`` there, the solver's ``x`` and slacks,
    the solution ``(y, z, …)`` in the program's own variables, the objective's code, the current
    forces, and a reason the geometry has no derivative found before (or None)."""

    lifted: Lifted
    program: ParametricProgram
    theta: Array
    x: Array
    s: Array
    solution: Array
    kind: str
    forces: Array | None
    why_not: str | None = None
    # d p / d L of the program's own data, as a function of its multipliers (a capacity along an axis
    # whose moments are scaled by the grasp's length scale L); None: the data do not scale with L
    length_pull: Callable[[Array], float] | None = None


def differentiated(
    spec: GraspSpec, solved: Solved, loads: Callable[[str, Array], Array],
    problem: Callable[[], GraspProblem], sensitivity: Sensitivity,
) -> dict[str, Any]:  # fmt: skip
    """The block of a differentiable optimum: ``loads(move, v)`` gives the load's (and the forces')
    numbers of the ``"optimum"`` (``v`` its multipliers), of a ``"family"``'s ``ζ`` and of a
    ``"face"`` move (``v`` the step, in the program's stated variables)."""
    p, s, x, lifted = solved.program, solved.s, solved.x, solved.lifted
    out = no_gradients(solved.why_not)
    binds = binding(p.program, s)
    polish = polished(p, solved.theta, x, binds)
    if polish.weak is not None:
        said = reached(problem(), p.program.row_labels[polish.weak])["message"]
        out["reason"] = f"{said} with a zero multiplier: the value has a different derivative on each side"
        return out
    z, family, face = polish.z, polish.family, optimal_face(p, binds)
    at: Point | None = None
    if solved.why_not is None:
        at = with_length(lifted, optimum(lifted, solved.solution, solved.theta, solved.forces, solved.kind, z),
                         solved.length_pull, z)  # fmt: skip
        if at.direct.kink is not None:  # no derivative in the geometry
            out["reason"], at = f"{at.direct.kink}: no derivative in the geometry", None
    geometry = at is not None
    main = _block(lifted, sensitivity, loads("optimum", z), at, geometry)
    moves = [_block(lifted, sensitivity, loads("family", zeta),
                    at and with_length(lifted, dual_response(lifted, at, zeta), solved.length_pull, zeta), geometry)
             for zeta in family.T]  # fmt: skip
    for step, back in _moving(p, face):
        move = at and primal_response(lifted, at, back, solved.kind)
        moves.append(_block(lifted, sensitivity, loads("face", step), move, geometry))
    kinked = _kinked(main, moves)
    out |= _unflattened(spec, lifted, sensitivity, main, kinked, solved.forces is not None, geometry)
    if kinked.any():
        by_multipliers = _kinked(main, moves[: family.shape[1]]).any()
        out["reason"] = _dependent(p, family, problem) if by_multipliers else _FACE
    rank = lifted.decomposition.rank_G
    if rank < 6 and out["contacts"] is not None and spec.matrices is None:
        for c in out["contacts"]:  # almost any move of a contact raises G's rank: a jump in what it resists
            c["position"], c["normal"] = [None] * 3, [None] * 3
        out["reason"] = (
            f"G has rank {rank} < 6 (the contacts resist only some wrenches), and moving a contact raises it: no "
            "derivative in the positions and normals"
        )
    out["differentiable"] = out["reason"] is None
    return out


def _moving(p: ParametricProgram, face: Array) -> list[tuple[Array, Array]]:
    """The optimal face's directions, as stated and in ``(y, z, …)``. The fiber's ``z`` moving alone
    counts: it moves no force, but the joints and the object, whose derivatives it can move."""
    k = p.program.n_y
    back = face if p.coordinates is None else np.vstack([p.coordinates @ face[:k], face[k:]])
    return list(zip(face.T, back.T, strict=True))


def _theta_numbers(compiled: CompiledGrasp, d_theta: Array, forces: Array | None) -> Array:
    """The load's and the current forces' numbers from ``d p / d θ``."""
    if compiled.clarabel.parametric.program.margin_index is not None:  # max_margin: the value is −p
        d_theta = -d_theta
    parts = [d_theta @ compiled.load_map]
    if forces is not None:
        parts.append(d_theta @ forces_map(compiled))
    return np.concatenate(parts)


def _block(lifted: Lifted, sensitivity: Sensitivity, loads: Array, at: Point | None, geometry: bool) -> Array:
    """Every number of the block, flat: ``loads``, then the geometry's (from the adjoints at ``at``;
    zeros where ``at`` is None, a family's move that the geometry does not see)."""
    if not geometry:
        return loads
    if at is None:
        return np.concatenate([loads, np.zeros(sensitivity.T.shape[0])])
    m = lifted.decomposition.matrices
    return np.concatenate([loads, sensitivity.T @ flat(adjoints(lifted, at), m)])


def sensitivity(spec: GraspSpec, compiled: CompiledGrasp) -> Sensitivity:
    """The geometry's linear map of ``spec``, made once per compiled grasp (which is per geometry)."""
    made = compiled.memo.get("sensitivity")
    if made is None:
        made = compiled.memo.setdefault("sensitivity", sensitivity_of(spec, compiled.decomposition.matrices))
    return made


def _kinked(main: Array, moves: list[Array]) -> Array:
    """Where the block's numbers move along a family of multipliers or the optimal face (bool, flat)."""
    if not moves:
        return np.zeros(len(main), dtype=bool)
    M = np.abs(np.vstack(moves))
    scale = max(float(np.abs(main).max(initial=0.0)), float(M.max(initial=0.0)), 1e-300)
    return M.max(axis=0) > KINK * scale


def _unflattened(
    spec: GraspSpec, lifted: Lifted, sensitivity: Sensitivity, flat_numbers: Array, kinked: Array, forces: bool,
    geometry: bool,
) -> dict[str, Any]:  # fmt: skip
    """The block's fields from its flat numbers, None where kinked."""
    values: list[float | None] = [None if k else float(v) for v, k in zip(flat_numbers, kinked, strict=True)]
    out: dict[str, Any] = {"load": values[:6]}
    at = 6
    if forces:
        l = len(lifted.decomposition.E)
        out["current_forces"], at = values[at : at + l], at + l
    if geometry:
        out["contacts"], out["joints"] = unflattened(spec, sensitivity, values[at:])
    return out


def _dependent(p: ParametricProgram, family: Array, problem: Callable[[], GraspProblem]) -> str:
    """The reason of a derivative that moves with the multipliers: the limits in the family's support."""
    rows = sorted({int(r) for r in np.flatnonzero(np.abs(family).max(axis=1) > 1e-9)
                   if p.program.row_labels[r][0] != "lambda"})  # a capacity's λ ≥ 0 names no limit  # fmt: skip
    stated = problem()
    said = _listed([reached(stated, p.program.row_labels[r])["message"] for r in rows])
    return (
        f"the limits that bind are not independent ({said}): the multipliers are not unique, so the value has a "
        "kink in the numbers left null"
    )


def _listed(messages: list[str]) -> str:
    """Each distinct message once, in order."""
    return "; ".join(dict.fromkeys(messages))


def forces_map(compiled: CompiledGrasp) -> Array:
    """``∂θ/∂t_c`` (l + e + 6, l): how ``θ = (t0, y0, u_w)`` moves with the current forces (a
    property of the geometry: made once per compiled grasp)."""
    made = compiled.memo.get("forces map")
    if made is not None:
        return made
    d = compiled.decomposition
    l = len(d.E)
    if compiled.subspace != "active":  # the internal subspace holds no preload: θ is the load's
        made = np.zeros((compiled.load_map.shape[0], l))
    else:
        Y_E, Y_P = d.coordinate_maps
        made = np.vstack([d.P @ Y_P, Y_E, d.load_to_object @ d.matrices.G])
    return compiled.memo.setdefault("forces map", made)
