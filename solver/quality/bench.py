"""The quality benchmark: what an evaluation costs against one solve of the same grasp, side by side.

``solve``          ``solver.solve(spec)`` on a grasp seen before (compiled program reused);
``capacity``       the 12-axis capacity in the active subspace (one capacity program,
                   set up once; each direction changes only λ's column);
``evaluate``       ``evaluate(spec)``: the 12 axes in both subspaces (24 capacity solves);
``solve_cold``, ``evaluate_cold``  the same with every cache cleared (a new candidate grasp);
``min_friction``   ``evaluate(spec, min_friction=True)`` minus nothing: the full call with
                   the bisection in both subspaces.

Timed in turn, round after round, like :mod:`solver.bench`: the ratios are the result.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from typing import Any

from .. import cache
from ..bench import _interleaved
from ..examples import example
from ..solve import solve
from ..spec import parse_spec
from .evaluate import capacities, evaluate

CASES = ["paper-4.1-preloaded", "paper-4.4", "allegro-power"]
METHODS = ["solve", "capacity", "evaluate", "solve_cold", "evaluate_cold", "min_friction"]


def _cold(fn: Callable[[], Any]) -> Callable[[int], Any]:
    def run(_: int) -> Any:
        cache.shared.clear()
        return fn()

    return run


def bench_case(name: str, budget: float = 2.0) -> dict[str, Any]:
    spec = parse_spec(example(name))
    runs: dict[str, Callable[[int], Any]] = {
        "solve": lambda _: solve(spec),
        "capacity": lambda _: capacities(spec, "active"),
        "evaluate": lambda _: evaluate(spec),
        "solve_cold": _cold(lambda: solve(spec)),
        "evaluate_cold": _cold(lambda: evaluate(spec)),
        "min_friction": lambda _: evaluate(spec, min_friction=True),
    }
    row: dict[str, Any] = {"case": name, "contacts": len(spec.contacts)}
    for method, times in _interleaved(runs, budget, max_rounds=100).items():
        row[method] = statistics.median(times)
    return row


def run(cases: list[str] = CASES, budget: float = 2.0) -> list[dict[str, Any]]:
    return [bench_case(name, budget) for name in cases]


def table(rows: list[dict[str, Any]]) -> str:
    head = f"{'case':<20} {'n':>3} " + " ".join(f"{m:>15}" for m in METHODS)
    out = [head, "-" * len(head)]
    for r in rows:
        cells = [f"{r[m] * 1e3:7.2f} ({r[m] / r['solve']:4.1f}x)" for m in METHODS]
        out.append(f"{r['case']:<20} {r['contacts']:>3} " + " ".join(f"{c:>15}" for c in cells))
    out.append("times: median ms per call (ratio to one warm solve of the same grasp);")
    out.append("capacity: 12 axes, active; evaluate: 12 axes, active and internal;")
    out.append(
        "evaluate_cold / solve_cold: "
        + ", ".join(f"{r['case']} {r['evaluate_cold'] / r['solve_cold']:.1f}x" for r in rows)
    )
    return "\n".join(out)
