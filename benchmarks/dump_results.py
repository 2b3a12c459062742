"""Every shipped example's answers, written to one JSON file: run it before and after a change that
must not move a number, and compare the two files byte for byte.

    python benchmarks/dump_results.py before.json      # on the old commit
    python benchmarks/dump_results.py after.json       # on the new one
    cmp before.json after.json

Each example is solved under three objectives (max_margin, min_force and min_change at a 0.1 N
margin) in both subspaces, and with gradients; it is analysed, evaluated along the axes, and its
preload designed for two loads. Times are left out (they differ from run to run); an error is
written as its repr, so that a change in what is refused shows too.
"""

from __future__ import annotations

import json
import sys
import warnings
from collections.abc import Callable
from typing import Any

from graspopt import solver
from graspopt.solver import example, example_names

OBJECTIVES = ({"kind": "max_margin"}, {"kind": "min_force", "margin": 0.1}, {"kind": "min_change", "margin": 0.1})
LOADS = [[0, 0, -1, 0, 0, 0], [1, 0, 0, 0, 0, 0]]  # the design's [N, N·m]


def untimed(x: Any) -> Any:
    """``x`` without the fields that hold times."""
    if isinstance(x, dict):
        return {k: untimed(v) for k, v in x.items() if not k.endswith("time_s") and k != "seconds"}
    if isinstance(x, list):
        return [untimed(v) for v in x]
    return x


def answer(compute: Callable[..., Any], *args: Any, **options: Any) -> Any:
    """``compute(*args, **options)`` untimed, or the repr of what it raised."""
    try:
        return untimed(compute(*args, **options))
    except Exception as exc:  # noqa: BLE001 - what is refused is part of the dump
        return repr(exc)


def dump() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in example_names():
        spec = example(name)
        for objective in OBJECTIVES:
            for subspace in ("active", "internal"):
                given = spec | {"objective": objective}
                out[f"{name}/{objective['kind']}/{subspace}"] = answer(solver.solve, given, subspace=subspace)
        out[f"{name}/analyse"] = answer(solver.analyse, spec)
        out[f"{name}/evaluate"] = answer(solver.evaluate, spec)
        out[f"{name}/gradients"] = answer(solver.solve, spec, gradients=True)
        out[f"{name}/design"] = answer(solver.design_preload, spec, LOADS)
    return out


if __name__ == "__main__":
    warnings.simplefilter("ignore")  # the physical checks' warnings are in the answers
    with open(sys.argv[1], "w") as f:
        json.dump(dump(), f, sort_keys=True, default=repr)
