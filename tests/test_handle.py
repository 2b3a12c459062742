"""The compiled handle (docs/results.md; for control loops): its results are solve()'s."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SpecError, cache
from graspopt.solver.model.examples import example
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import solve_specs

TIMES = ("solve_time_s", "total_time_s")


def _close(a, b, where: str, tol: float = 1e-12) -> None:
    """Equal: numbers to ``tol`` (relative, and absolute below 1), everything else exactly."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            _close(a[k], b[k], f"{where}.{k}", tol)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _close(x, y, f"{where}[{i}]", tol)
    elif isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= tol * max(1.0, abs(a), abs(b)), (where, a, b)
    else:
        assert a == b, (where, a, b)


def _same(a: dict, b: dict, exact: bool = False) -> None:
    """Equal results but the timings: numbers to 1e-12 when both solved the program the same way;
    to the solver's accuracy (1e-6 of the forces' scale) when one Clarabel solver was set up with
    this load and the other, set up with an earlier one (it equilibrates its data then), was updated."""
    a, b = copy.deepcopy(a), copy.deepcopy(b)
    for r in (a, b):
        for k in TIMES:
            r["solver"].pop(k)
    scale = 1.0 + max((abs(x) for x in a["t"]), default=0.0)
    _close(a, b, "result", 1e-12 if exact else 1e-6 * scale)


@settings(max_examples=60)
@given(solve_specs(), st.lists(st.floats(-20, 20), min_size=6, max_size=6), st.booleans())
def test_the_handle_gives_solves_answer_on_random_grasps(spec, wrench, with_forces):
    handle = solver.compile(spec)
    current = None
    if with_forces:
        l = solver.parse_spec(spec).l  # noqa: E741
        current = np.linspace(-3, 3, l).tolist()
    got = handle.solve(load=wrench, current_forces=current)
    cache.shared.clear()  # so that solve() sets its solver up with this load, as the handle did
    edited = spec | {"load": {"force": wrench[:3], "moment": wrench[3:]}}
    if current is not None:
        edited["current_forces"] = current
    _same(got, solver.solve(edited), exact=True)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy", "osqp"])
def test_a_problem_stated_afresh_uses_the_calls_load_and_forces(backend):
    """The diagnosis of an infeasible grasp, and the backends other than Clarabel, state the
    problem from a spec with this call's load and forces: the answer is still solve()'s."""
    spec = example("paper-4.1-capped") | {"solver": backend}
    if backend == "osqp":  # a QP solver: the linearised cones
        spec["friction_model"] = {"kind": "pyramid", "facets": 8}
    handle = solver.compile(spec)
    l = solver.parse_spec(spec).l  # noqa: E741
    for wrench, current in (([0, 0, -12.0, 0, 0, 0], None), ([0.5, 0, -3.0, 0, 0, 0], np.linspace(0, 2, l).tolist())):
        got = handle.solve(load=wrench, current_forces=current)
        edited = spec | {"load": {"force": wrench[:3], "moment": wrench[3:]}, "current_forces": current}
        want = solver.solve(edited)
        _same(got, want)
        assert got["infeasibility"] == want["infeasibility"]


def test_a_sweep_is_one_solve_per_load_in_order():
    handle = solver.compile(example("paper-4.4"))
    loads = [[0, 0, -fz, 0, 0, 0] for fz in (1.0, 5.0, 9.81, 20.0)]
    sweep = handle.solve_many(loads)
    assert [r["status"] for r in sweep] == ["optimal"] * 4
    for w, r in zip(loads, sweep, strict=True):
        spec = example("paper-4.4") | {"load": {"force": w[:3], "moment": w[3:]}}
        _same(r, solver.solve(spec))
    assert handle.solve()["margin"] == solver.solve(example("paper-4.4"))["margin"]  # the spec's own load


@pytest.mark.parametrize(
    "load",
    [
        [0, 0, float("nan"), 0, 0, 0],
        [0, 0, float("inf"), 0, 0, 0],
        [0, 0, -2e9, 0, 0, 0],
        [0, 0, 1, 0, 0],  # five
        "123456",  # six characters that read as numbers
        [0, 0, "x", 0, 0, 0],
        [0, 0, None, 0, 0, 0],
        3.0,  # not a sequence
    ],
)
def test_the_handle_refuses_a_load_that_is_not_six_finite_numbers(load):
    handle = solver.compile(example("paper-4.4"))
    with pytest.raises(SpecError, match="load: give six finite numbers"):
        handle.solve(load=load)


def test_the_handle_checks_its_arguments():
    handle = solver.compile(example("paper-4.4"))
    assert handle.solve(load=(0, 0, -1e9, 0, 0, 0))["status"]  # the bound itself is allowed
    for forces in ([1.0] * 3, [float("nan")] * 12, ["a"] * 12, "1" * 12):
        with pytest.raises(SpecError, match=r"current_forces: give 12 finite numbers"):
            handle.solve(current_forces=forces)
    with pytest.raises(SpecError, match="contacts"):
        solver.compile({"contacts": []})


def test_threads_sharing_a_handle_get_each_their_own_answer():
    """Threads re-solve one compiled grasp at once (its set-up solver serves one of them, the
    others set up their own): every answer is the one the same load gets alone. (The read-out
    runs holding the GIL, so this cannot catch a shared work space; its own is per call.)"""
    from concurrent.futures import ThreadPoolExecutor

    handle = solver.compile(example("paper-4.4"))
    loads = [[0.3 * np.sin(k), 0.2 * np.cos(k), -9.81 - 0.1 * k, 0, 0, 0.01 * k] for k in range(24)]
    alone = [handle.solve(load=w) for w in loads]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(lambda w: handle.solve(load=w), loads * 8))
    for k, r in enumerate(together):
        _same(r, alone[k % len(loads)])


def _arrays_are(got, want: dict) -> None:
    """``solve_arrays``' answer is ``solve``'s t, Δq, margin, status and holds, exactly (the same
    compiled solver, the same read-out)."""
    assert isinstance(got.t, np.ndarray) and got.t.tolist() == want["t"]
    if want["joint_displacement"] is None:
        assert got.joint_displacement is None
    else:
        assert isinstance(got.joint_displacement, np.ndarray)
        assert got.joint_displacement.tolist() == want["joint_displacement"]
    assert (got.margin, got.status, got.holds) == (want["margin"], want["status"], want["holds"])


@settings(max_examples=60)
@given(solve_specs(), st.lists(st.floats(-20, 20), min_size=6, max_size=6), st.booleans())
def test_solve_arrays_is_solves_answer_without_the_dicts(spec, wrench, with_forces):
    current = np.linspace(-3, 3, solver.parse_spec(spec).l).tolist() if with_forces else None
    handle, twin = solver.compile(spec), solver.compile(spec)  # each its own set-up solver
    _arrays_are(handle.solve_arrays(np.array(wrench), current), twin.solve(load=wrench, current_forces=current))
    _arrays_are(handle.solve_arrays(wrench, current), twin.solve(load=wrench, current_forces=current))


def test_solve_arrays_checks_its_arguments_and_serves_threads():
    from concurrent.futures import ThreadPoolExecutor

    handle = solver.compile(example("paper-4.4"))
    with pytest.raises(SpecError, match="load: give six finite numbers"):
        handle.solve_arrays([0, 0, float("nan"), 0, 0, 0])
    with pytest.raises(SpecError, match=r"current_forces: give 12 finite numbers"):
        handle.solve_arrays([0, 0, -1, 0, 0, 0], [1.0] * 3)
    loads = [[0.3 * np.sin(k), 0.2 * np.cos(k), -9.81 - 0.1 * k, 0, 0, 0.01 * k] for k in range(24)]
    alone = [handle.solve_arrays(w) for w in loads]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(handle.solve_arrays, loads * 8))
    for k, r in enumerate(together):
        want = alone[k % len(loads)]
        scale = 1.0 + float(np.abs(want.t).max())
        np.testing.assert_allclose(r.t, want.t, atol=1e-6 * scale)  # a thread may set up its own solver
        assert r.status == want.status
