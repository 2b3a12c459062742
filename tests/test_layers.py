"""The spec walks down the numerics' layers: followed from ``solve()``, it climbs back up at most
three times, and a compiled handle's load never reaches the spec's layers.

A *stay* is a call whose arguments include the spec (the validated model, or the dict it came
as), in a module of ``graspopt.solver``; consecutive calls in one module are one stay. A *climb*
is a stay in a higher layer than the one before it, the layers being import-linter's contract
in pyproject.toml. The three that remain: validation to the URDF's resolution, the model's
checks to the numeric grasp, and the spec's joint names to the lazily built matrices.
"""

from __future__ import annotations

import sys
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from graspopt.bench.timing import clear_caches
from graspopt.solver import compile, example, example_names, solve
from graspopt.solver.model.spec import GraspSpec

MOST_CLIMBS = 3


def _layers() -> dict[str, int]:
    """Each package of graspopt.solver and its depth in the contract (0: the top)."""
    config = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    (numerics,) = [c for c in config["tool"]["importlinter"]["contracts"] if c.get("containers") == ["graspopt.solver"]]
    return {name.strip(): depth for depth, row in enumerate(numerics["layers"]) for name in row.split("|")}


LAYERS = _layers()


def _calls(run: Callable[[], Any], handed: Callable[[Any], bool]) -> list[str]:
    """The modules of graspopt.solver (their package path below it) whose functions ``run`` calls
    with an argument for which ``handed`` is true, in order, consecutive repeats as one."""
    stays: list[str] = []

    def profile(frame: Any, event: str, _: Any) -> None:
        module = frame.f_globals.get("__name__", "")
        if event != "call" or not module.startswith("graspopt.solver."):
            return
        code = frame.f_code
        names = code.co_varnames[: code.co_argcount + code.co_kwonlyargcount]
        if any(handed(frame.f_locals.get(n)) for n in names):
            where = module.removeprefix("graspopt.solver.")
            if not stays or stays[-1] != where:
                stays.append(where)

    sys.setprofile(profile)
    try:
        run()
    finally:
        sys.setprofile(None)
    return stays


def _is_spec(x: Any) -> bool:
    return isinstance(x, GraspSpec) or (isinstance(x, dict) and "contacts" in x)


def climbs(stays: list[str]) -> list[tuple[str, str]]:
    """The steps from one stay to the next that go up a layer."""
    depth = [LAYERS[s.split(".")[0]] for s in stays]
    return [(a, b) for a, b, da, db in zip(stays, stays[1:], depth, depth[1:], strict=False) if db < da]


def test_the_counting_sees_a_climb():
    assert climbs(["results.solve", "kinematics.grasp", "model.schema", "kinematics.matrices"]) == [
        ("model.schema", "kinematics.matrices")
    ]
    assert climbs(["results.solve", "optimisation.problem", "model.schema"]) == []


@pytest.mark.parametrize("name", [n for n in example_names() if n != "bad-normal"])  # that one is refused
def test_a_cold_solve_climbs_back_up_at_most_three_times(name):
    spec = example(name)
    clear_caches()
    stays = _calls(lambda: solve(spec), _is_spec)
    assert stays[0] == "results.solve" and "kinematics.grasp" in stays
    assert len(climbs(stays)) <= MOST_CLIMBS, f"{name}: {climbs(stays)} in {stays}"


@pytest.mark.parametrize("name", ["paper-4.4", "allegro-power"])
def test_a_handle_load_never_reaches_the_spec_layers(name):
    handle = compile(example(name))
    load = [0.0, 0.0, -1.0, 0.0, 0.0, 0.1]
    forces = np.asarray(solve(example(name))["t"])
    for run in (lambda: handle.solve(load=load), lambda: handle.solve_arrays(load, forces)):
        everywhere = _calls(run, lambda _: True)
        assert "results.handle" in everywhere
        reached = [m for m in everywhere if m.startswith("kinematics") or m == "model.spec"]
        assert reached == [], f"{name}: the call reached {reached}"
