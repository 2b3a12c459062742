"""``design_preload``: the preload to close a grasp with, for every load it must hold (docs/design.md).

The design program (:mod:`.preload_program`) chooses the preload ``s`` and every load's
``y_k`` at once. The answer is then checked the way a planner will use it:
with the designed preload held (``current_forces``), each load is solved by the
compiled grasp, exactly as ``solve`` would. That gives each load's margin,
``Δq_k`` from the spec's current state and its validity report. The same solves
with the current preload give the margins the design gains over.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..kinematics.grasp import grasp_of
from ..kinematics.resolve import parse_spec
from ..linalg import Array, chop
from ..model.errors import SpecError, numerical_failures
from ..model.schema import Objective
from ..model.spec import GraspSpec
from ..model.words import listed, unbalanced
from ..optimisation.assembly import stated
from ..optimisation.diagnosis import diagnose
from ..optimisation.problem import coordinates_of
from ..results.compiled import CompiledGrasp, compiled_of
from ..results.margins import ROUND_OFF, grasp_margin
from ..results.solve import Call, solve_compiled
from ..subspaces.analysis import decomposition_of
from ..subspaces.decomposition import Decomposition
from .loads import loads_of
from .preload_program import OBJECTIVES, DesignProgram, design_program, solve_design


def _options(objective: str, margin: float | None) -> float:
    if objective not in OBJECTIVES:
        raise SpecError([("objective", f"give one of {', '.join(OBJECTIVES)}, got {objective!r}")])
    if objective == "min_preload" and margin is None:
        raise SpecError([("margin", "min_preload needs the margin every contact keeps [N]")])
    if margin is not None and (isinstance(margin, bool) or not isinstance(margin, int | float) or abs(margin) > 1e9
                               or not np.isfinite(margin)):  # fmt: skip
        raise SpecError([("margin", "give a finite number [N]")])
    return float(margin or 0.0)


def _per_load(spec: GraspSpec, loads: Array, current: list[float]) -> tuple[CompiledGrasp, list[dict[str, Any]]]:
    """Each load solved (max_margin) with the forces ``current`` held [N, N·m], on the compiled
    grasp of the shared cache: what ``solve`` answers for that load and those forces; and that
    compiled grasp."""
    spec = spec.model_copy(update={"objective": Objective(kind="max_margin"), "current_forces": current})
    g = grasp_of(spec)
    compiled = compiled_of(g, "active")
    start, held = time.perf_counter(), np.asarray(current, dtype=float)
    return compiled, [solve_compiled(g, compiled, False, start, Call(w, held)) for w in loads]


def _load_entry(name: str, w: Array, r: dict[str, Any]) -> dict[str, Any]:
    return {
        "name": name,
        "load": w.tolist(),
        "status": r["status"],
        "holds": r["holds"],
        "margin": r["margin"],
        "weakest_contact": r["weakest_contact"],
        "weakest_contacts": r["weakest_contacts"],
        "message": r["message"],
        "t": r["t"],
        "joint_displacement": r["joint_displacement"],
        "validity": r["validity"],
    }


def _preload_contacts(compiled: CompiledGrasp, forces: Array) -> list[dict[str, Any]]:
    """Each contact's share of the preload ``P s``: normal and tangential force [N], normal moment
    [N·m], read as a result's contacts are."""
    keys = ("name", "normal_force", "tangential_force", "normal_moment")
    return [{key: c[key] for key in keys} for c in compiled.readout.reader.contacts(forces)]


def _worst(results: list[dict[str, Any]], names: list[str]) -> tuple[float | None, list[str]]:
    """The smallest per-load margin and every load that has it, in order (None, [] if any load has none)."""
    margins = [r["margin"] if r["status"] == "optimal" else None for r in results]
    if any(m is None for m in margins):
        return None, []
    return grasp_margin(names, margins)


def _blocking(spec: GraspSpec, d: Decomposition, loads: Array, names: list[str], objective: str, m: float) -> str:
    """Why no preload works: the loads that no preload can hold alone under the design's own limits
    (and its required margin, for min_preload), each with what blocks it in ``solve``'s words."""
    kind, margin = ("max_margin", 0.0) if objective == "max_margin" else ("min_change", m)
    said, g = [], grasp_of(spec)
    for w, name in zip(loads, names, strict=True):
        _, report = diagnose(stated(g.at(w, g.current_forces), d, "designable", (kind, margin)))
        if report:
            said.append(f"{name}: " + "; ".join(r["message"] for r in report))
    if said:
        return "no preload holds every load: " + "; ".join(said)
    return "each load alone can be held with some preload, but no one preload meets the limits for all of them"


def _unbalanced(d: Decomposition, loads: Array, names: list[str]) -> str | None:
    for w, name in zip(loads, names, strict=True):
        outside = d.unbalanced_load(w)
        if outside.any():
            return f"{name}: " + unbalanced(outside, d.unresisted)
    return None


def design_preload(
    spec: GraspSpec | dict[str, Any] | str | bytes,
    loads: Any,
    objective: str = "max_margin",
    margin: float | None = None,
) -> dict[str, Any]:
    """The one preload that makes the grasp hold across all ``loads`` (docs/design.md).

    Parameters
    ----------
    spec
        A grasp spec; its ``current_forces`` is the current state (the preload it
        has now, and where ``Δq`` starts from); its ``load`` is not used.
    loads
        A list of wrenches (6-vectors [N, N·m] or ``{force, moment}``), or the
        object's weight in several orientations: ``{"weight": W, "orientations":
        [...]}`` or ``{"weight": W, "sample": n, "seed": s}`` (W [N]).
    objective
        ``max_margin`` (the worst margin over every contact and load, maximised)
        or ``min_preload`` (the least Σ f_n of the preload with every margin ≥ ``margin``).
    margin
        The margin every contact keeps, for ``min_preload`` [N].
    """
    start = time.perf_counter()
    s = parse_spec(spec)
    m = _options(objective, margin)
    W, names = loads_of(loads)
    with numerical_failures():
        d = decomposition_of(grasp_of(s))
        out = _design(s, d, W, names, objective, m)
    return {"name": s.name, "objective": objective, "required_margin": m, **out, "time_s": time.perf_counter() - start}


def _design(s: GraspSpec, d: Decomposition, W: Array, names: list[str], objective: str, m: float) -> dict[str, Any]:
    empty: dict[str, Any] = {"worst_margin": None, "hardest_load": None, "hardest_loads": [], "preload": None,
                             "current_preload_worst_margin": None, "gain": None, "loads": []}  # fmt: skip
    said = _unbalanced(d, W, names)
    if said is not None:
        return {"status": "unbalanced", "message": said, **empty}
    program = design_program(s, d, W, objective, m)
    sol = solve_design(program)
    solver = {"status": sol.raw_status, "iterations": sol.iterations, "solve_time_s": sol.solve_time}
    if sol.status == "infeasible":
        return {"status": "infeasible", "message": _blocking(s, d, W, names, objective, m), **empty, "solver": solver}
    if sol.status != "optimal" or sol.x is None:
        said = "the preload is unbounded" if sol.status == "unbounded" else "the design program did not solve"
        return {"status": sol.status, "message": f"{said} ({sol.raw_status})", **empty, "solver": solver}
    s_star, _, s_min = program.split(sol.x)
    y0, _ = coordinates_of(d, grasp_of(s).current_forces)
    forces = d.P @ s_star
    forces = chop(
        forces, ROUND_OFF * float(np.abs(forces / d.matrices.unit_scale).max(initial=0.0)) * d.matrices.unit_scale
    )
    # checked as a planner will use it: max_margin per load, the designed preload held
    held = (d.E @ y0 + forces).tolist()
    compiled, designed = _per_load(s, W, held)
    worst, hardest = _worst(designed, names)
    now = _current(program, s, d, W)
    value = s_min if objective == "max_margin" else worst
    return {
        "status": "optimal",
        "message": _message(objective, worst, hardest, now, m),
        "worst_margin": value,
        "hardest_load": hardest[0] if hardest else None,
        "hardest_loads": hardest,
        "preload": {
            "s": s_star.tolist(),
            "forces": forces.tolist(),
            "current_forces": held,
            "contacts": _preload_contacts(compiled, forces),
        },
        "current_preload_worst_margin": now,
        "gain": _gain(worst, now),
        "loads": [_load_entry(n, w, r) for n, w, r in zip(names, W, designed, strict=True)],
        "solver": solver,
    }


def _current(program: DesignProgram, spec: GraspSpec, d: Decomposition, loads: Array) -> float | None:
    """The worst margin over the loads with the current preload held [N]: one max_margin program
    with the preload fixed; None when the current preload cannot meet every load's limits."""
    if not program.has_margin:  # min_preload (or no contact with a margin): state the max_margin one
        program = design_program(spec, d, loads, "max_margin")
        if not program.has_margin:
            return None
    _, s0 = coordinates_of(d, grasp_of(spec).current_forces)
    fixed = program.held(s0)
    found = solve_design(fixed)
    return None if found.status != "optimal" or found.x is None else fixed.split(found.x)[2]


def _gain(worst: float | None, now: float | None) -> float | None:
    """How much the worst margin rises over the current preload's [N]. For max_margin it is never
    negative, since the current preload is one the design could choose; min_preload may trade
    margin for less preload. A gain within the design's accuracy (1e-6 of the margins, and of
    1 N) either way is round-off and reads 0: the current preload is already the design."""
    if worst is None or now is None:
        return None
    gain = worst - now
    return 0.0 if abs(gain) <= 1e-6 * max(1.0, abs(now)) else gain


def _message(objective: str, worst: float | None, hardest: list[str], now: float | None, m: float) -> str:
    if worst is None:
        return "the designed preload does not give every load a solution (see the loads)"
    verdict = "holds every load" if worst >= 0 else "cannot make every load hold"
    at = listed(hardest)
    said = f"the designed preload {verdict}: worst margin {worst:.4g} N, at {at}"
    if objective == "min_preload":
        said = f"the least preload that keeps every margin ≥ {m:.4g} N {verdict}: worst margin {worst:.4g} N, at {at}"
    if now is not None:
        said += f"; the current preload's worst margin is {now:.4g} N"
    return said
