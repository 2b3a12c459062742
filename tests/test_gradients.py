"""The objective's derivative (solve(spec, gradients=True)) against two independent references:
central differences of solve() itself, and cvxpy's derivative of the margin program written here
from the definitions (diffcp's implicit differentiation of its optimality conditions, not the
envelope theorem the solver uses). And where there is no derivative, the reason (docs/results.md,
gradients)."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import decompose, grasp_matrices, parse_spec
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.model.examples import example

MARGIN = ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4", "allegro-fingertip", "mujoco-three-finger-box"]


def _value(spec: dict, w: np.ndarray, forces: list[float] | None = None) -> float:
    given = spec | {"load": w.tolist()} | ({"current_forces": forces} if forces is not None else {})
    return solver.solve(given)["objective"]["value"]


def _central(spec: dict, w: np.ndarray, h: float) -> np.ndarray:
    return np.array([(_value(spec, w + h * e) - _value(spec, w - h * e)) / (2 * h) for e in np.eye(6)])


def _close_where_given(got: list[float | None], want: np.ndarray) -> None:
    given = [i for i, v in enumerate(got) if v is not None]
    assert len(given) >= 3, got  # the in-plane components at least
    _close([got[i] for i in given], want[given])  # type: ignore[misc]


def _close(got: list[float], want: np.ndarray) -> None:
    """Within what the differences can resolve: the solver's answers carry ~1e-8 of error, a step
    of 1e-3 of the load divides it by the step, and the value's curvature adds O(step²)."""
    np.testing.assert_allclose(got, want, rtol=1e-3, atol=1e-4 * max(1.0, float(np.abs(want).max())))


@pytest.mark.parametrize("name", MARGIN)
def test_the_margins_load_gradient_is_the_central_difference_of_solve(name):
    """Where a component is null the value has a kink in it (the planar grasps' out-of-plane
    load: tests/test_gradients.py, test_a_planar_grasps_kinks_are_null_and_real)."""
    spec = example(name)
    r = solver.solve(spec, gradients=True)
    g = r["gradients"]
    assert g["differentiable"] == (g["reason"] is None), g
    w = parse_spec(spec).wrench()
    _close_where_given(g["load"], _central(spec, w, 1e-3 * max(1.0, float(np.abs(w).max()))))


@pytest.mark.parametrize(("name", "objective"), [
    ("paper-4.4", {"kind": "min_force", "margin": 0.5}),
    ("paper-4.4", {"kind": "min_force", "margin": 0.5, "norm": "squared"}),
    ("paper-4.4", {"kind": "min_effort", "margin": 0.2}),
    ("paper-4.4", {"kind": "min_change", "margin": 1.0}),
])  # fmt: skip
def test_the_other_objectives_gradients_are_the_central_differences(name, objective):
    """Objectives whose program's objective moves with θ (min_change's y0, a squared norm's t0)."""
    spec = example(name) | {"objective": objective}
    g = solver.solve(spec, gradients=True)["gradients"]
    w = parse_spec(spec).wrench()
    _close_where_given(g["load"], _central(spec, w, 1e-3 * float(np.abs(w).max())))


def test_the_current_forces_gradient_is_the_central_difference():
    """The preload held and the current y both come from the measured forces: here the least
    squeeze with a 0.5 N margin, corrected to a 1 N one."""
    least = solver.solve(example("paper-4.4") | {"objective": {"kind": "min_force", "margin": 0.5}})["t"]
    spec = example("paper-4.4") | {"current_forces": least, "objective": {"kind": "min_change", "margin": 1.0}}
    s = parse_spec(spec)
    g = solver.solve(spec, gradients=True)["gradients"]
    assert len(g["current_forces"]) == s.l
    t, w, h = np.asarray(s.current_forces), s.wrench(), 1e-3
    fd = [
        (_value(spec, w, (t + h * e).tolist()) - _value(spec, w, (t - h * e).tolist())) / (2 * h) for e in np.eye(s.l)
    ]
    _close_where_given(g["current_forces"], np.array(fd))
    _close_where_given(g["load"], _central(spec, w, 1e-3 * float(np.abs(w).max())))


def _cvxpy_margin_gradient(spec: dict) -> np.ndarray:
    """d(max margin)/dw from the definitions: t = −G_K^+ w + E y, each contact's cone
    |(f·o1, f·o2[, (μ/γ) m·n])| ≤ μ f·n − s and f_min ≤ f·n ≤ f_max, maximise s; cvxpy's backward
    (diffcp) of the optimum with respect to the parameter w."""
    s = parse_spec(spec)
    m = grasp_matrices(s)
    d = decompose(m, s.rank_tolerance)
    w = cp.Parameter(6, value=s.wrench())
    y, margin = cp.Variable(d.e), cp.Variable()
    t = -d.GK_pinv @ w + d.E @ y
    f_min, f_max = s.limits.normal_force
    cons = []
    for i, c in enumerate(s.contacts):
        wrench = m.wrench_map[6 * i : 6 * i + 6] @ t
        n, (o1, o2) = m.normals[i], m.tangents[i]
        fn = n @ wrench[:3]
        tangential = [o1 @ wrench[:3], o2 @ wrench[:3]]
        if c.model == "soft_finger":
            tangential.append(c.friction / c.torsional_friction * (n @ wrench[3:]))
        cons += [cp.SOC(c.friction * fn - margin, cp.hstack(tangential)), fn >= f_min]
        if f_max is not None:
            cons.append(fn <= f_max)
    problem = cp.Problem(cp.Maximize(margin), cons)
    assert problem.is_dpp()
    problem.solve(requires_grad=True, eps=1e-10)
    y.gradient, margin.gradient = np.zeros(d.e), 1.0
    problem.backward()
    return np.asarray(w.gradient)


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.3", "paper-4.4"])
def test_the_load_gradient_is_cvxpys_derivative_of_the_program_written_from_the_definitions(name):
    spec = example(name)
    g = solver.solve(spec, gradients=True)["gradients"]
    _close_where_given(g["load"], _cvxpy_margin_gradient(spec))


def test_a_limit_met_exactly_has_no_derivative_and_says_which():
    """A normal-force cap set at exactly the force the optimum has anyway: one more limit binds
    where the others already fix the optimum, so the multipliers are not unique, and the margin's
    derivative differs on each side of the cap."""
    spec = example("paper-4.1")
    free = solver.solve(spec, gradients=True)
    assert free["gradients"]["differentiable"]
    cap = max(c["normal_force"] for c in free["contacts"])
    capped = spec | {"limits": spec["limits"] | {"normal_force": [0.0, cap]}}
    g = solver.solve(capped, gradients=True)["gradients"]
    assert not g["differentiable"] and g["load"] is None and g["contacts"] is None
    assert g["reason"] == (
        f"contact c1 reaches its maximum normal force {cap:.4g} N with a zero multiplier: the value has a different "
        "derivative on each side"
    )


@pytest.mark.parametrize(
    ("spec", "reason"),
    [
        (example("paper-4.1-capped"), "there is no optimum: the limits cannot all hold (infeasible)"),
        (example("paper-4.4") | {"solver": "cvxpy"}, "gradients come from Clarabel's multipliers: solver clarabel"),
    ],
)
def test_where_there_is_no_derivative_the_block_says_why(spec, reason):
    g = solver.solve(spec, gradients=True)["gradients"]
    assert g == {"load": None, "current_forces": None, "contacts": None, "joints": None, "differentiable": False,
                 "reason": reason}  # fmt: skip


def test_an_answer_not_of_the_compiled_program_is_not_differentiated():
    """Limits met within round-off are answered by the widened problem (another program, perhaps
    cvxpy's): its multipliers are not the compiled program's, so no derivative is read off them."""
    from types import SimpleNamespace

    from graspopt.solver.optimisation.backends import Solution
    from graspopt.solver.results.compiled import build
    from graspopt.solver.results.gradients import gradients

    compiled = build(grasp_of(parse_spec(example("paper-4.4"))))
    n = len(compiled.clarabel.parametric.program.q)
    widened = SimpleNamespace(x=[0.0] * (n + 2), s=[], z=[])
    for sol in (
        Solution("optimal", None, 1.0, 1, 0.0, "clarabel", "", widened),
        Solution("optimal", None, 1.0, 1, 0.0, "cvxpy", ""),
    ):
        g = gradients(parse_spec(example("paper-4.4")), compiled, sol, np.zeros(1), None, lambda: None, None)  # type: ignore[arg-type]
        assert not g["differentiable"] and g["reason"].startswith("the answer is the widened problem's"), g


def test_without_gradients_the_result_has_no_block():
    assert "gradients" not in solver.solve(example("paper-4.4"))


def test_the_cli_and_the_service_give_the_same_block(tmp_path):
    """``graspopt solve --gradients`` and ``POST /v1/solve?gradients=true``: the Python answer,
    the service's validated against its own result model."""
    import json
    import subprocess
    import sys

    from fastapi.testclient import TestClient
    from graspopt.service.app import app
    from graspopt.solver.model.result import SolveResult

    spec = example("paper-4.4")
    want = solver.solve(spec, gradients=True)["gradients"]
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    done = subprocess.run([sys.executable, "-m", "graspopt.cli", "solve", str(path), "--gradients"],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["gradients"] == want
    with TestClient(app) as client:
        r = client.post("/v1/solve?gradients=true", json=spec)
        assert r.status_code == 200 and r.json()["gradients"] == want
        SolveResult.model_validate(r.json())
        assert "gradients" not in client.post("/v1/solve", json=spec).json()
