"""``evaluate``: how good a grasp is, as a planner ranks candidates (docs/quality.md).

Per direction, the load capacity in the active subspace (what the joints can
do, the preload held) and with every internal force free (``internal``: what an
analysis that ignores the hand's defectivity would promise), side by side; the
score is the smallest capacity. Optionally the minimum friction, both ways.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..kinematics.grasp import Grasp, grasp_of
from ..kinematics.resolve import parse_spec
from ..linalg import Array
from ..model.errors import numerical_failures
from ..model.schema import CONTACT_MODELS, Objective
from ..model.spec import GraspSpec
from ..model.words import listed, unbalanced
from ..optimisation.problem import load_displacement_of, theta_of
from ..results.compiled import CompiledGrasp, compiled_of
from ..results.gradients import no_gradients
from ..results.margins import ROUND_OFF, grasp_margin
from ..results.solve import HOLD_TOLERANCE, solve_compiled
from ..subspaces.analysis import decomposition_of
from ..subspaces.decomposition import Decomposition
from .capacity import Capacity, CapacityProgram, compiled_capacity, reports, sentence
from .capacity_gradients import capacity_gradients
from .directions import directions_of
from .friction import TOLERANCE, min_friction
from .robust import first_order, tightened, uncertainty

SUBSPACES = ("active", "internal")


def _base(g: Grasp, compiled: CompiledGrasp) -> dict[str, Any]:
    """Whether the base load is held (every margin ≥ the required one, every limit met), from the
    solve of it (an unbounded objective is a feasible one: held)."""
    margin = g.goal.margin
    r = solve_compiled(g, compiled, False, time.perf_counter())
    ok = r["status"] == "unbounded" or (
        r["status"] == "optimal" and (r["margin"] is None or r["margin"] >= margin - HOLD_TOLERANCE)
    )
    return {
        "held": ok,
        "status": r["status"],
        "margin": r["margin"],
        "message": r["message"],
        "validity": r["validity"],
    }


def _found(
    compiled: CompiledGrasp, program: CapacityProgram, c: Capacity, base: tuple[Array, Array, Array],
    direction: tuple[Array, Array],
) -> dict[str, Any]:  # fmt: skip
    """A direction's entry from its solved capacity (the keys ``_entry`` leaves to fill): ``base``
    the parameters ``(t0, y0, u0)`` of the base load, ``direction`` its ``(t_d, u_d)``; ``Δq`` read
    by the subspace's compiled grasp as a solve's is (None with every internal force free)."""
    (t0, y0, u0), (t_d, u_d) = base, direction
    if c.status == "unbounded":
        return {"unbounded": True, "limited_by": "nothing: the grasp holds any multiple of this direction"}
    if c.status != "optimal" or c.y is None or c.capacity is None:
        # the base load is held (checked first), so λ = 0 is feasible: only the edge of it, or numerics
        return {"limited_by": f"the capacity program did not solve ({c.status})"}
    limits = reports(program, c.limits)
    capacity = c.capacity
    # a load change the solver cannot tell from none (its tolerances are about 1e-8 of the forces) is none
    if capacity * float(np.abs(t_d).max()) <= ROUND_OFF * max(1.0, float(np.abs(t0).max(initial=0.0))):
        capacity = 0.0
    y = c.y
    if program.fiber is not None:  # the least Δq at capacity: the forces fix y alone
        y = program.fiber.settled(y, t0 + c.capacity * t_d, y0, u0 + c.capacity * u_d)
    y0 = np.concatenate([y0, np.zeros(len(y) - len(y0))])  # the fiber's z start at 0
    return {
        "capacity": capacity,
        "limited_by": sentence(limits),
        "limit": limits[0] if limits else None,
        "limits": limits,
        "joint_displacement": compiled.readout.reader.joint_displacement(y, y0),
    }


def _entry(name: str, row: Array) -> dict[str, Any]:
    return {"name": name, "direction": row.tolist(), "capacity": None, "unbounded": False,
            "limited_by": None, "limit": None, "limits": [], "joint_displacement": None}  # fmt: skip


def _capacities(
    spec: GraspSpec,
    d: Decomposition,
    subspace: str,
    rows: Array,
    names: list[str],
    gradients: bool = False,
    scaled: bool = False,
) -> dict[str, Any]:
    """One subspace's capacities (``scaled``: the directions' moments are the length scale times a
    unit, which the gradients differentiate too)."""
    g = grasp_of(spec)
    compiled = compiled_of(g, subspace)
    base = _base(g, compiled)
    out: dict[str, Any] = {"base_load_held": base["held"], "base": base, "score": None, "weakest_direction": None,
                           "weakest_directions": [], "resisted_score": None, "unresisted_directions": []}  # fmt: skip
    found = [_entry(n, r) for r, n in zip(rows, names, strict=True)]
    out["directions"] = found
    if not base["held"]:
        for r in found:
            r["limited_by"] = "the base load is not held"
            if gradients:
                r["gradients"] = no_gradients("the base load is not held: there is no capacity")
        if gradients:
            out["score_gradients"] = {"direction": None} | no_gradients("the base load is not held")
        return out
    solver = compiled_capacity(g, d, subspace)
    t0, y0, u0 = theta_of(d, subspace, g.load, g.current_forces)
    balanced = []
    for k, row in enumerate(rows):
        outside = d.unbalanced_load(row)
        if outside.any():  # no λ > 0 is balanced: the capacity is 0, and the reason is the free motion
            said = unbalanced(outside, d.unresisted, what="direction")
            limit = {"kind": "equilibrium", "message": said}
            found[k] |= {"capacity": 0.0, "limited_by": said, "limit": limit, "limits": [limit]}
        else:
            balanced.append(k)
    parts = [(d.load_part(rows[k]), load_displacement_of(d, subspace, rows[k], None)) for k in balanced]
    for k, part, c in zip(balanced, parts, solver.solve(t0, y0, u0, parts), strict=True):
        found[k] |= _found(compiled, solver.program, c, (t0, y0, u0), part)
        if gradients:
            found[k]["gradients"] = _capacity_block(spec, compiled, solver.program, c, (t0, y0, u0), part,
                                                    rows[k] if scaled else None)  # fmt: skip
    # ties as for the weakest contact: within 1e-6 of the smallest, each is named in order
    out["score"], tied = grasp_margin([r["name"] for r in found], [r["capacity"] for r in found])
    out["weakest_direction"], out["weakest_directions"] = (tied[0] if tied else None), tied
    if gradients:
        out["score_gradients"] = _score_block(found, tied)
    # a pinch that cannot resist spin about its axis scores 0 whatever its fingers do: ranked by the rest
    unresisted = [r["limit"] is not None and r["limit"]["kind"] == "equilibrium" for r in found]
    out["unresisted_directions"] = [r["name"] for r, no in zip(found, unresisted, strict=True) if no]
    resisted = [r for r, no in zip(found, unresisted, strict=True) if not no]
    out["resisted_score"] = grasp_margin([r["name"] for r in resisted], [r["capacity"] for r in resisted])[0]
    return out


def _capacity_block(
    spec: GraspSpec, compiled: CompiledGrasp, program: CapacityProgram, c: Capacity, base: tuple[Array, Array, Array],
    direction: tuple[Array, Array], scaled: Array | None,
) -> dict[str, Any]:  # fmt: skip
    """A direction's gradients block, or the reason it has none."""
    if c.status != "optimal" or c.x is None:
        return no_gradients(f"there is no finite capacity to differentiate ({c.status})")
    if spec.solver != "clarabel":
        return no_gradients("gradients come from Clarabel's multipliers: solver clarabel")
    return capacity_gradients(spec, compiled, program, c, base, direction, scaled)


def _score_block(found: list[dict[str, Any]], tied: list[str]) -> dict[str, Any]:
    """The score's gradients: its weakest direction's, named; a tie of directions is a kink."""
    if not tied:
        return {"direction": None} | no_gradients("no direction has a capacity")
    if len(tied) > 1:
        said = ", ".join(tied)
        return {"direction": None} | no_gradients(f"directions {said} tie for the smallest capacity: a kink")
    entry = next(r for r in found if r["name"] == tied[0])
    block = entry.get("gradients") or no_gradients(str(entry["limited_by"]))
    return {"direction": tied[0]} | block


def capacities(spec: GraspSpec, subspace: str = "active", directions: Any = "axes") -> dict[str, Any]:
    """The capacity block of one subspace alone (:func:`evaluate` gives both): for sweeps and benchmarks."""
    d = decomposition_of(grasp_of(spec))
    rows, names = directions_of(directions, d.matrices.length_scale)
    return _capacities(spec, d, subspace, rows, names)


def _robust(spec: GraspSpec, given: Any, rows: Array, names: list[str]) -> dict[str, Any]:
    """The active capacities of the grasp tightened to the cones every uncertainty allows; with a
    position uncertainty ε, their first-order bounds and the best margin's (``position``)."""
    delta, alpha, epsilon = uncertainty(given)
    tight = tightened(spec, delta, alpha)
    found = _capacities(tight, decomposition_of(grasp_of(tight)), "active", rows, names, gradients=epsilon > 0.0)
    mu = [c.friction if CONTACT_MODELS[c.model].friction else None for c in tight.contacts]
    out = {"friction": delta, "normal_angle": alpha, "contact_friction": mu, **found}
    if epsilon > 0.0:
        out["position"] = _position_bounds(tight, found, epsilon)
        for r in out["directions"]:
            r.pop("gradients", None)
        out.pop("score_gradients", None)
    return out


def _position_bounds(tight: GraspSpec, found: dict[str, Any], epsilon: float) -> dict[str, Any]:
    """First-order bounds for contact points within ``ε`` [m] of the tightened grasp: its best
    margin's (max_margin) and each capacity's and the score's."""
    widest = tight.model_copy(update={"objective": Objective(kind="max_margin")})
    g = grasp_of(widest)
    best = solve_compiled(g, compiled_of(g), False, time.perf_counter(), gradients=widest)
    margin, why = first_order(best["objective"]["value"] if best["status"] == "optimal" else None,
                              best.get("gradients"), epsilon)  # fmt: skip
    capacities = []
    for r in found["directions"]:
        bound, said = first_order(r["capacity"], r.get("gradients"), epsilon)
        capacities.append({"name": r["name"], "capacity": bound, "reason": said})
    bounded = [c["capacity"] for c in capacities if c["capacity"] is not None]
    complete = len(bounded) == sum(r["capacity"] is not None for r in found["directions"])
    return {
        "epsilon": epsilon,
        "margin": margin,
        "margin_reason": why,
        "score": min(bounded) if bounded and complete else None,
        "capacities": capacities,
    }


def _friction(spec: GraspSpec, d: Decomposition, subspace: str, tolerance: float) -> dict[str, Any]:
    found = min_friction(spec, d, subspace, tolerance)
    k = found.scale
    friction = [None if k is None or c.friction is None else k * c.friction for c in spec.contacts]
    return {"scale": k, "friction": friction, "tolerance": tolerance, "steps": found.steps, "reason": found.reason}


def _message(active: dict[str, Any], internal: dict[str, Any]) -> str:
    if not active["base_load_held"]:
        return "the base load is not held, so there is no capacity: " + active["base"]["message"]
    valid = active["base"]["validity"]
    outside = ""
    if valid["linear_model_ok"] is False:
        warned = "; ".join(valid["warnings"])
        outside = f"the base answer is outside the linear model ({warned}), and the capacities are measured from it: "
    return outside + _capacity_sentence(active, internal)


def _capacity_sentence(active: dict[str, Any], internal: dict[str, Any]) -> str:
    if active["score"] is None:
        said = "the grasp holds any multiple of every direction given (nothing bounds it)"
    else:
        tied = [r for r in active["directions"] if r["name"] in active["weakest_directions"]]
        stops = {r["limited_by"] for r in tied}
        if len(stops) == 1:  # mirror directions stopped alike: the reason once
            along = f"{listed([r['name'] for r in tied])} ({tied[0]['limited_by']})"
        else:
            along = listed([f"{r['name']} ({r['limited_by']})" for r in tied])
        said = f"capacity score {active['score']:.4g}, along {along}"
        if active["unresisted_directions"] and active["resisted_score"] is not None:
            said += (
                f"; over the directions it resists (no contact resists {listed(active['unresisted_directions'])}): "
                f"{active['resisted_score']:.4g}"
            )
    if internal["score"] is not None:
        said += f"; with every internal force free: {internal['score']:.4g}"
    return said


def evaluate(
    spec: GraspSpec | dict[str, Any] | str | bytes,
    directions: Any = "axes",
    min_friction: bool = False,
    tolerance: float = TOLERANCE,
    robust: Any = None,
    gradients: bool = False,
) -> dict[str, Any]:
    """Load capacity per direction and, if asked, the minimum friction (docs/quality.md).

    Parameters
    ----------
    spec
        A grasp spec; its ``load`` is the base load ``w0``, ``objective.margin``
        (default 0) the margin every contact must keep [N].
    directions
        ``"axes"`` (the 12 ± axis wrenches, moments scaled by the grasp's length
        scale), ``{"sample": n, "seed": s}``, or a list of 6-vectors [N, N·m].
    min_friction
        Also find the smallest friction scale ``κ*`` that holds the base load.
    tolerance
        Relative tolerance of ``κ*`` [-].
    robust
        ``{"friction": δ, "normal_angle": α [rad]}``: also the margin and the capacities that hold
        for every friction coefficient down to ``(1 − δ) μ`` and every normal within ``α`` (the
        ``robust`` block; docs/quality.md, robust).
    gradients
        Each direction's capacity, and the score, with its ``gradients`` block: the derivative by
        the load, the current forces and the grasp's numbers, as a solve's (docs/quality.md,
        gradients).

    Returns
    -------
    The result of docs/quality.md as a JSON-ready dict.
    """
    start = time.perf_counter()
    s = parse_spec(spec)
    if not 1e-9 <= tolerance <= 0.1:
        raise ValueError(f"tolerance must be within [1e-9, 0.1], got {tolerance!r}")
    with numerical_failures():
        d = decomposition_of(grasp_of(s))
        rows, names = directions_of(directions, d.matrices.length_scale)
        scaled = not isinstance(directions, list)  # the axes and the samples scale their moments by L
        active, internal = (_capacities(s, d, sub, rows, names, gradients, scaled) for sub in SUBSPACES)
        friction = None
        if min_friction:
            friction = _friction(s, d, "active", tolerance) | {"internal": _friction(s, d, "internal", tolerance)}
        certain = None if robust is None else _robust(s, robust, rows, names)
    return {
        "name": s.name,
        "message": _message(active, internal),
        "required_margin": s.objective.margin or 0.0,
        "length_scale": d.matrices.length_scale,
        **active,
        "internal": internal,
        "min_friction": friction,
        **({} if certain is None else {"robust": certain}),
        "time_s": time.perf_counter() - start,
    }
