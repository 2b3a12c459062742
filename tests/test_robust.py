"""Robust margins and capacities (evaluate(spec, robust=…)): the tightened cones are the
intersections of the cones allowed, so an answer that holds in them holds in every cone the
uncertainty allows, checked here on sampled cones; and the edges of the option (docs/quality.md,
robust)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import parse_spec
from graspopt.solver.model.errors import SpecError
from graspopt.solver.model.examples import example
from graspopt.solver.quality import evaluate
from graspopt.solver.quality.robust import tightened, tightened_friction, uncertainty


def _tilted(n: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` turned by ``angle`` about a random axis perpendicular to it."""
    axis = np.cross(n, rng.normal(size=3))
    axis /= np.linalg.norm(axis)
    return n * math.cos(angle) + np.cross(axis, n) * math.sin(angle)


@pytest.mark.parametrize(("delta", "alpha"), [(0.1, 0.0), (0.0, 0.1), (0.2, 0.15)])
def test_the_tightened_answer_holds_in_every_cone_the_uncertainty_allows(delta, alpha):
    """Hard fingertips: the forces solved in the tightened cones, with a margin ≥ 0 there, lie
    inside every sampled cone of friction in [(1 − δ) μ, μ] about a normal within α."""
    spec = example("mujoco-three-finger-box")
    s = solver.parse_spec(spec)
    tight = tightened(s, delta, alpha)
    r = solver.solve(tight)
    assert r["holds"], r["message"]
    rng = np.random.default_rng(1)
    for c, given in zip(r["contacts"], s.contacts, strict=True):
        f, n = np.asarray(c["force"]), np.asarray(given.normal)
        for _ in range(200):
            mu = given.friction * rng.uniform(1 - delta, 1)
            m = _tilted(n, rng.uniform(0, alpha), rng)
            normal = float(f @ m)
            assert mu * normal - float(np.linalg.norm(f - normal * m)) >= -1e-9 * float(np.linalg.norm(f)), c["name"]


def test_the_tightened_cone_is_the_intersection():
    """μ′ = tan(atan((1 − δ) μ) − α): the half-angle shrinks by α, and nothing is left past it."""
    assert tightened_friction(1.0, 0.0, 0.0) == pytest.approx(1.0)
    assert tightened_friction(1.0, 0.5, 0.0) == pytest.approx(0.5)
    assert tightened_friction(1.0, 0.0, math.pi / 8) == pytest.approx(math.tan(math.pi / 8))
    assert tightened_friction(0.5, 0.0, 0.6) == 1e-12  # α beyond atan 0.5 = 0.46: only a push along n


def test_no_uncertainty_is_the_nominal_grasp_and_more_costs_margin():
    spec = example("mujoco-three-finger-box")
    nominal = evaluate(spec, robust={})
    assert nominal["robust"]["score"] == pytest.approx(nominal["score"], rel=1e-9)
    assert nominal["robust"]["base"]["margin"] == pytest.approx(nominal["base"]["margin"], rel=1e-9)
    scores = [evaluate(spec, robust={"friction": d, "normal_angle": a})["robust"]["score"]
              for d, a in [(0.0, 0.0), (0.1, 0.0), (0.1, 0.05), (0.2, 0.1)]]  # fmt: skip
    assert scores == sorted(scores, reverse=True) and scores[-1] < scores[0]
    r = evaluate(spec, robust={"friction": 0.1, "normal_angle": 0.05})["robust"]
    mu = [c["friction"] for c in spec["contacts"]]
    assert r["contact_friction"] == pytest.approx([math.tan(math.atan(0.9 * m) - 0.05) for m in mu])


@pytest.mark.parametrize(
    ("given", "field"),
    [({"friction": 1.0}, "robust.friction"), ({"normal_angle": -0.1}, "robust.normal_angle"),
     ({"angle": 0.1}, "robust.angle"), ([0.1], "robust")],
)  # fmt: skip
def test_a_bad_uncertainty_is_refused_naming_the_field(given, field):
    with pytest.raises(SpecError) as info:
        uncertainty(given)
    assert info.value.errors[0][0] == field


def test_the_cli_and_the_service_give_the_robust_block(tmp_path):
    from fastapi.testclient import TestClient
    from graspopt.service.app import app
    from graspopt.solver.quality.models import EvaluateResult

    spec = example("mujoco-three-finger-box")
    robust = {"friction": 0.1, "normal_angle": 0.05}
    want = evaluate(spec, robust=robust)["robust"]
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    cli = [sys.executable, "-m", "graspopt.cli", "evaluate", str(path)]
    done = subprocess.run([*cli, "--robust", json.dumps(robust)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["robust"]["score"] == want["score"]
    table = subprocess.run([*cli, "--robust", json.dumps(robust), "--format", "table"], capture_output=True, text=True)
    assert table.returncode == 0, table.stderr
    assert "  robust, μ down to (1 − 0.1) μ and normals within 0.05 rad: base load held (margin " in table.stdout
    bad = subprocess.run([*cli, "--robust", '{"friction": 2}'], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.strip() == "graspopt: error: --robust: friction: give a number in [0, 1)"
    with TestClient(app) as client:
        r = client.post("/v1/evaluate", json={"spec": spec, "robust": robust})
        assert r.status_code == 200, r.text
        assert r.json()["robust"]["score"] == want["score"]
        EvaluateResult.model_validate(r.json())
        refused = client.post("/v1/evaluate", json={"spec": spec, "robust": {"friction": 2}})
        assert refused.status_code == 422 and "robust.friction" in refused.text


def test_the_position_bound_is_the_first_order_worst_case():
    """robust.position ε: the best margin less ε Σ_i |∂margin/∂c_i|. Moving each contact by ε
    against its gradient reaches it to first order (within 2 % of the drop at ε = 0.1 mm), and no
    point of 200 sampled inside the balls falls further below it than that."""
    import copy

    spec = example("paper-4.1-preloaded")
    eps = 1e-4
    r = evaluate(spec, robust={"friction": 0.1, "position": eps})["robust"]["position"]
    tight = copy.deepcopy(spec)
    for c, t in zip(tight["contacts"], tightened(parse_spec(spec), 0.1, 0.0).contacts, strict=True):
        c["friction"] = t.friction
    tight["objective"] = {"kind": "max_margin"}
    best = solver.solve(tight, gradients=True)
    value, grads = best["objective"]["value"], [np.asarray(c["position"]) for c in best["gradients"]["contacts"]]
    drop = value - r["margin"]
    assert drop == pytest.approx(eps * sum(np.linalg.norm(g) for g in grads), rel=1e-12) and drop > 0.1

    def moved(offsets: list[np.ndarray]) -> float:
        s = copy.deepcopy(tight)
        for c, o in zip(s["contacts"], offsets, strict=True):
            c["position"] = (np.asarray(c["position"]) + o).tolist()
        return solver.solve(s)["objective"]["value"]

    worst = moved([-eps * g / np.linalg.norm(g) for g in grads])
    assert abs(worst - r["margin"]) <= 0.02 * drop
    rng = np.random.default_rng(7)
    for _ in range(200):
        offsets = [eps * rng.uniform() ** (1 / 3) * u / np.linalg.norm(u) for u in rng.standard_normal((3, 3))]
        assert moved(offsets) >= r["margin"] - 0.02 * drop


def test_the_matrix_form_has_no_position_bound_and_says_why():
    r = evaluate(example("mujoco-three-finger-box"), robust={"position": 1e-3})["robust"]["position"]
    assert r["margin"] is None and r["margin_reason"] == "the matrix form gives no contact positions to move"
