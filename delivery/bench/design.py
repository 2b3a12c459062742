"""The preload-design benchmark: a 3-contact grasp held in 24 orientations, against one solve.

``solve``   ``solver.solve(spec)`` on a grasp seen before;
``design``  ``design_preload(spec, weight in 24 seeded orientations)``: the design program
            (p + 24 e + 1 variables), the current preload's program, and 24 compiled solves
            that report each load;
``design_cold``  the same with every cache cleared.

Timed in turn, round after round, like :mod:`graspopt.bench.solve`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from graspopt.solver.design.design import design_preload
from graspopt.solver.kinematics.resolve import parse_spec
from graspopt.solver.model.examples import example
from graspopt.solver.results.solve import solve

from .timing import medians, ms_table, uncached

CASES = ["paper-4.1-small-motion", "paper-4.4"]
LOADS = {"weight": 9.81, "sample": 24, "seed": 1}
METHODS = ["solve", "design", "design_cold"]


def bench_case(name: str, budget: float = 2.0) -> dict[str, Any]:
    spec = parse_spec(example(name))
    runs: dict[str, Callable[[int], Any]] = {
        "solve": lambda _: solve(spec),
        "design": lambda _: design_preload(spec, LOADS),
        "design_cold": uncached(lambda: design_preload(spec, LOADS)),
    }
    row: dict[str, Any] = {"case": name, "contacts": len(spec.contacts), "loads": LOADS["sample"]}
    return row | medians(runs, budget)


def run(cases: list[str] = CASES, budget: float = 2.0) -> list[dict[str, Any]]:
    return [bench_case(name, budget) for name in cases]


def table(rows: list[dict[str, Any]]) -> str:
    out = ms_table(rows, METHODS, "solve", [("case", "case", 24), ("contacts", "n", 3), ("loads", "loads", 5)])
    out.append("times: median ms per call (ratio to one warm solve of the same grasp); loads: the weight in")
    out.append("seeded random orientations")
    return "\n".join(out)
