"""The quality benchmark: what an evaluation costs against one solve of the same grasp, side by side.

``solve``          ``solver.solve(spec)`` on a grasp seen before (compiled program reused);
``capacity``       the 12-axis capacity in the active subspace (one capacity program,
                   set up once; each direction changes only λ's column);
``evaluate``       ``evaluate(spec)``: the 12 axes in both subspaces (24 capacity solves);
``solve_cold``, ``evaluate_cold``  the same with every cache cleared (a new candidate grasp);
``min_friction``   ``evaluate(spec, min_friction=True)`` minus nothing: the full call with
                   the bisection in both subspaces.

Timed in turn, round after round, like :mod:`graspopt.bench.solve`: the ratios are the result.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from graspopt.solver.kinematics.resolve import parse_spec
from graspopt.solver.model.examples import example
from graspopt.solver.quality.evaluate import capacities, evaluate
from graspopt.solver.results.solve import solve

from .timing import medians, ms_table, uncached

CASES = ["paper-4.1-preloaded", "paper-4.4", "allegro-power"]
METHODS = ["solve", "capacity", "evaluate", "solve_cold", "evaluate_cold", "min_friction"]


def bench_case(name: str, budget: float = 2.0) -> dict[str, Any]:
    spec = parse_spec(example(name))
    runs: dict[str, Callable[[int], Any]] = {
        "solve": lambda _: solve(spec),
        "capacity": lambda _: capacities(spec, "active"),
        "evaluate": lambda _: evaluate(spec),
        "solve_cold": uncached(lambda: solve(spec)),
        "evaluate_cold": uncached(lambda: evaluate(spec)),
        "min_friction": lambda _: evaluate(spec, min_friction=True),
    }
    row: dict[str, Any] = {"case": name, "contacts": len(spec.contacts)}
    return row | medians(runs, budget)


def run(cases: list[str] = CASES, budget: float = 2.0) -> list[dict[str, Any]]:
    return [bench_case(name, budget) for name in cases]


def table(rows: list[dict[str, Any]]) -> str:
    out = ms_table(rows, METHODS, "solve", [("case", "case", 20), ("contacts", "n", 3)])
    out.append("times: median ms per call (ratio to one warm solve of the same grasp);")
    out.append("capacity: 12 axes, active; evaluate: 12 axes, active and internal;")
    cold = ", ".join(f"{r['case']} {r['evaluate_cold'] / r['solve_cold']:.1f}x" for r in rows)
    out.append(f"evaluate_cold / solve_cold (a new candidate grasp): {cold}")
    return "\n".join(out)
