"""The objective's derivative in the geometry (solve(spec, gradients=True)'s ``contacts`` and
``joints``) against central differences of solve() on perturbed specs, on the paper's grasps, the
simulator's, the URDF hand's and random ones; and the kinks, which are null and real.

The differences resolve a derivative only as far as the answers they difference are exact, so
the references here solve with Clarabel's tolerances at 1e-13 (the solver under test runs with
the same settings: both sides see the same program) and take Richardson's combination of two
steps, which cancels the step's square."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import parse_spec
from graspopt.solver.model.examples import example
from graspopt.solver.optimisation.backends import clarabel_
from hypothesis import Phase, given, settings

from tests.strategies import fingertip_specs, solve_specs


@pytest.fixture
def tight(monkeypatch):
    """Clarabel at 1e-13 (gap and feasibility), with the compiled grasps built afresh."""
    _tightened(monkeypatch)
    yield
    from graspopt.solver import cache

    cache.shared.clear()


_SUBSPACE = ["active"]  # the subspace the references solve over (a test may set it)


def _value(spec: dict[str, Any]) -> float:
    return solver.solve(spec, subspace=_SUBSPACE[0])["objective"]["value"]


def _richardson(f, h: float) -> float:  # type: ignore[no-untyped-def]
    """``f(h)`` a central difference with step ``h``: the combination without its ``h²`` term."""
    return (4.0 * f(h / 2) - f(h)) / 3.0


def _moved(spec: dict[str, Any], path: tuple[Any, ...], by: float) -> dict[str, Any]:
    out = copy.deepcopy(spec)
    at = out
    for k in path[:-1]:
        at = at[k]
    at[path[-1]] = at[path[-1]] + by
    return out


def _along(spec: dict[str, Any], path: tuple[Any, ...], h: float) -> float:
    return _richardson(lambda s: (_value(_moved(spec, path, s)) - _value(_moved(spec, path, -s))) / (2 * s), h)


def _turned(spec: dict[str, Any], i: int, toward: np.ndarray, h: float) -> float:
    """The central difference of the value as contact ``i``'s unit normal turns toward ``toward``."""
    n = np.asarray(parse_spec(spec).contacts[i].normal)

    def at(a: float) -> float:
        out = copy.deepcopy(spec)
        out["contacts"][i]["normal"] = (np.cos(a) * n + np.sin(a) * toward).tolist()
        return _value(out)

    return _richardson(lambda s: (at(s) - at(-s)) / (2 * s), h)


def _pairs(spec: dict[str, Any], g: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Every number of the geometry's block that is given, and its central difference."""
    from graspopt.solver.kinematics.grasp import grasp_of
    from graspopt.solver.results.compiled import compiled_of

    m = compiled_of(grasp_of(parse_spec(spec)), _SUBSPACE[0]).decomposition.matrices
    got, want = [], []
    for i, c in enumerate(g["contacts"]):
        given = spec["contacts"][i]
        for a, v in enumerate(c["position"] or []):
            if v is not None:
                got.append(v)
                want.append(_along(spec, ("contacts", i, "position", a), 1e-6))
        for o in m.tangents[i]:
            if all(v is not None or abs(x) < 1e-12 for v, x in zip(c["normal"], o, strict=True)):
                got.append(sum((v or 0.0) * x for v, x in zip(c["normal"], o, strict=True)))
                want.append(_turned(spec, i, o, 1e-6))
        for key, h in (("friction", 1e-6), ("torsional_friction", 1e-3 * (given.get("torsional_friction") or 1))):
            if c[key] is not None:
                got.append(c[key])
                want.append(_along(spec, ("contacts", i, key), h))
        for key, v in (c["compliance"] or {}).items():
            if v is not None:
                got.append(v)
                want.append(_along(spec, ("contacts", i, "compliance", key), 1e-2 * given["compliance"][key]))
    for j, joint in enumerate(g["joints"]):
        if joint["stiffness"] is not None and "joints" in spec:
            got.append(joint["stiffness"])
            want.append(_along(spec, ("joints", j, "stiffness"), 1e-3 * spec["joints"][j]["stiffness"]))
    return np.array(got), np.array(want)


def _agrees(spec: dict[str, Any]) -> dict[str, Any]:
    """The block's geometry agrees with central differences to 1e-4 of the gradient's norm (of 1e-2
    of the value where the gradient is smaller: the differences' own round-off, 1e-13 of the value
    over steps of 1e-6, is then the larger)."""
    r = solver.solve(spec, subspace=_SUBSPACE[0], gradients=True)
    g = r["gradients"]
    assert g["contacts"] is not None, g["reason"]
    got, want = _pairs(spec, g)
    assert len(got)
    floor = 1e-2 * max(1.0, abs(r["objective"]["value"]))
    if r["analysis"]["rank_G"] < 6:  # coincident contacts (hypothesis's simplest fingers): no positions
        assert all(c["normal"] == [None] * 3 for c in g["contacts"]) and "rank" in g["reason"]
    err = float(np.abs(got - want).max()) / max(float(np.linalg.norm(want)), floor)
    worst = int(np.argmax(np.abs(got - want)))
    assert err <= 1e-4, (err, worst, got[worst], want[worst], len(got))
    return g


@pytest.mark.parametrize(
    ("name", "objective"),
    [
        ("paper-4.1", None),
        ("paper-4.2", None),
        ("paper-4.3", None),
        ("paper-4.4", None),
        ("paper-4.4", {"kind": "min_force", "margin": 0.5}),
        ("paper-4.4", {"kind": "min_effort", "margin": 0.2}),
        ("paper-4.4", {"kind": "min_change", "margin": 1.0}),
        ("paper-4.4-small-motion", None),
        ("mujoco-three-finger-box", None),
        ("allegro-fingertip", None),
    ],
)
def test_the_geometrys_derivatives_are_the_central_differences_of_solve(tight, name, objective):
    _agrees(example(name) | ({"objective": objective} if objective else {}))


@settings(max_examples=8, phases=[Phase.explicit, Phase.generate])
@given(fingertip_specs(fingers=3))
def test_random_fingertip_grasps_derivatives_are_the_central_differences(spec):
    with pytest.MonkeyPatch.context() as mp:
        _tightened(mp)
        r = solver.solve(spec)
        if r["status"] == "optimal":
            _agrees(spec)


@settings(max_examples=8, phases=[Phase.explicit, Phase.generate])
@given(solve_specs(max_contacts=4))
def test_random_whole_limb_grasps_derivatives_are_the_central_differences(spec):
    with pytest.MonkeyPatch.context() as mp:
        _tightened(mp)
        r = solver.solve(spec, gradients=True)
        if r["status"] == "optimal" and r["gradients"]["contacts"] is not None:
            _agrees(spec)


def _tightened(mp: pytest.MonkeyPatch) -> None:
    """Clarabel's settings at 1e-13 in the solve's and the capacities' programs (imported by name
    there), the shared cache cleared: what the fixture does, and a hypothesis example inside its
    own MonkeyPatch context (fixtures run once per test)."""
    from graspopt.solver import cache
    from graspopt.solver.quality import capacity

    plain = clarabel_.settings

    def settings_(*args, **kwargs):
        s = plain(*args, **kwargs)
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-13
        s.tol_ktratio, s.max_iter = 1e-10, 400
        return s

    mp.setattr(clarabel_, "settings", settings_)
    mp.setattr(capacity, "settings", settings_)
    cache.shared.clear()


def test_at_most_a_quarter_of_random_optima_lack_a_derivative_and_those_say_why():
    """40 seeded random whole-limb grasps (the bench's: fingertip, phalanx and palm contacts, 3 to 8
    of them, under their weight) at their best margin, and those that hold once more at the least
    squeeze keeping half of it: of all these optima, at most a quarter have a number without a
    derivative, and each of those says why."""
    from graspopt.bench.grasps import random_grasp

    optima = []
    for k in range(40):
        spec = random_grasp(3 + k % 6, seed=k)
        best = solver.solve(spec, gradients=True)
        optima.append(best)
        if best["status"] == "optimal" and best["margin"] > 0:
            least = {"kind": "min_force", "margin": 0.5 * best["margin"]}
            optima.append(solver.solve(spec | {"objective": least}, gradients=True))
    optima = [r for r in optima if r["status"] == "optimal"]
    lacking = [r for r in optima if not r["gradients"]["differentiable"]]
    assert len(optima) >= 30 and len(lacking) <= len(optima) / 4, (len(lacking), len(optima))
    assert all(r["gradients"]["reason"] for r in lacking)


def test_a_planar_grasps_kinks_are_null_and_real(tight):
    """Paper 4.4 is planar, and contact c2 sits at its cone's vertex (no tangential force): moving
    anything out of the plane lowers the margin on both sides. Those numbers are null, the reason
    says why, and the one-sided differences show the kink."""
    spec = example("paper-4.4")
    g = solver.solve(spec, gradients=True)["gradients"]
    assert not g["differentiable"] and "not independent (contact c2 slips)" in g["reason"]
    assert g["load"][0] is None and g["contacts"][1]["position"][0] is None
    assert None not in g["contacts"][1]["position"][1:]
    v, h = _value(spec), 1e-5
    right = (_value(_moved(spec, ("contacts", 1, "position", 0), h)) - v) / h
    left = (v - _value(_moved(spec, ("contacts", 1, "position", 0), -h))) / h
    assert right < -100.0 < 100.0 < left  # a ridge: −790 on one side, +790 on the other


def test_a_wrong_sign_breaks_the_agreement(tight, monkeypatch):
    """The comparison can fail: the equalities' multiplier ν with its sign flipped."""
    from graspopt.solver.results import adjoints

    plain = adjoints.equalities

    def flipped(*args):  # type: ignore[no-untyped-def]
        lam, nu = plain(*args)
        return lam, -nu

    monkeypatch.setattr(adjoints, "equalities", flipped)
    with pytest.raises(AssertionError):
        _agrees(example("paper-4.1"))


def test_matrix_forms_have_no_positions_and_k_given_whole_no_compliances():
    g = solver.solve(example("mujoco-three-finger-box"), gradients=True)["gradients"]
    assert all(c["position"] is None for c in g["contacts"])
    spec = example("paper-4.1")
    s = parse_spec(spec)
    from graspopt.solver import grasp_matrices

    whole = spec | {"stiffness_matrix": grasp_matrices(s).K.tolist()}
    g = solver.solve(whole, gradients=True)["gradients"]
    assert all(c["compliance"] is None for c in g["contacts"]) and all(j["stiffness"] is None for j in g["joints"])


def _configured(spec: dict[str, Any], joint: str, by: float) -> dict[str, Any]:
    """``spec`` with ``robot.configuration[joint]`` moved by ``by``, its contact points and normals
    carried with their links (pinocchio's forward kinematics, the base frame the root's)."""
    import pinocchio as pin
    from graspopt.solver.kinematics.resolve import kinematics_of

    before = parse_spec(spec)
    moved = copy.deepcopy(spec)
    moved["robot"]["configuration"][joint] = moved["robot"]["configuration"].get(joint, 0.0) + by
    after = parse_spec(moved)
    out = []
    for s in (before, after):
        kin = kinematics_of(s)
        data = kin.model.createData()
        pin.framesForwardKinematics(kin.model, data, kin.q)
        out.append((kin.model, data))
    for c in moved["contacts"]:
        if c["link"] is None:
            continue
        fid = out[0][0].getFrameId(c["link"])
        M0, M1 = out[0][1].oMf[fid], out[1][1].oMf[fid]
        R = M1.rotation @ M0.rotation.T
        c["position"] = (M1.translation + R @ (np.asarray(c["position"]) - M0.translation)).tolist()
        c["normal"] = (R @ np.asarray(c["normal"])).tolist()
    return moved


@pytest.mark.parametrize("name", ["allegro-fingertip", "allegro-power"])
def test_the_configurations_derivative_is_the_central_difference_with_the_points_on_their_links(tight, name):
    """The Allegro fingertip grasp: each actuated joint turned, its fingers' contacts carried along.
    The shipped fingertip spec has joints at their URDF limits, where the fiber (a fourth joint per
    three-component tip) is free: those fingers' numbers are null. With the limits ignored, every
    joint has its derivative. The power grasp holds a preload (p = 14), through which the joints'
    own turn of the displacement columns enters."""
    if name == "allegro-fingertip":
        shipped = solver.solve(example(name), gradients=True)["gradients"]
        assert "not unique" in shipped["reason"]
        assert sum(j["configuration"] is not None for j in shipped["joints"]) == 4
    spec = example(name)
    if name == "allegro-fingertip":
        spec["robot"]["joint_limits"] = "ignore"
    g = solver.solve(spec, gradients=True)["gradients"]
    assert g["differentiable"], g["reason"]
    got, want = [], []
    for joint in g["joints"]:
        if joint["configuration"] is None:
            continue
        name = joint["name"]
        got.append(joint["configuration"])
        want.append(_richardson(lambda h, n=name: (_value(_configured(spec, n, h))
                                                   - _value(_configured(spec, n, -h))) / (2 * h), 1e-5))  # fmt: skip
    got_, want_ = np.array(got), np.array(want)
    assert len(got_) == 16 and np.abs(want_).max() > 0.1  # the joints move the value
    err = float(np.abs(got_ - want_).max()) / float(np.linalg.norm(want_))
    assert err <= 1e-4, (err, got_, want_)


@pytest.fixture
def internal():
    """The references solve over every internal force."""
    _SUBSPACE[0] = "internal"
    yield
    _SUBSPACE[0] = "active"


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.3", "allegro-power"])
def test_over_every_internal_force_the_derivatives_are_the_central_differences_too(tight, internal, name):
    """What a synthesis that ignores the defectivity would climb: solve(…, subspace="internal")."""
    _agrees(example(name))


def _capacity(spec: dict[str, Any], k: int) -> float:
    from graspopt.solver.quality.evaluate import evaluate

    return evaluate(spec)["directions"][k]["capacity"]


@pytest.mark.parametrize(("name", "direction"), [
    ("paper-4.1-preloaded", "+fz"), ("paper-4.1-preloaded", "+my"), ("paper-4.4", "+fx"), ("paper-4.4", "-mx"),
    ("allegro-power", "-fy"), ("allegro-power", "+mx"),
])  # fmt: skip
def test_a_capacitys_derivatives_are_the_central_differences_of_evaluate(tight, name, direction):
    """evaluate(…, gradients=True): each direction's capacity, by the contacts' positions, μ and
    the base load ``w0``; the axes' moments scale with the length scale, which moves with the
    positions too. Steps of 1e-5: the capacity program answers to some 1e-6 even at 1e-13."""
    from graspopt.solver.quality.evaluate import evaluate

    spec = example(name)
    r = evaluate(spec, gradients=True)
    k = [d["name"] for d in r["directions"]].index(direction)
    g = r["directions"][k]["gradients"]
    assert g["contacts"] is not None, g["reason"]
    s = parse_spec(spec)
    got, want = [], []
    for i, c in enumerate(g["contacts"]):
        for a, v in enumerate(c["position"] or []):
            if v is not None:
                got.append(v)
                path = ("contacts", i, "position", a)
                want.append(_richardson(lambda h, p=path: (_capacity(_moved(spec, p, h), k)
                                                           - _capacity(_moved(spec, p, -h), k)) / (2 * h), 1e-5))  # fmt: skip
        if c["friction"] is not None:
            got.append(c["friction"])
            path = ("contacts", i, "friction")
            want.append(_richardson(lambda h, p=path: (_capacity(_moved(spec, p, h), k)
                                                       - _capacity(_moved(spec, p, -h), k)) / (2 * h), 1e-5))  # fmt: skip
    w = s.wrench()
    for a, v in enumerate(g["load"]):
        if v is not None:
            got.append(v)

            def at(h, a=a):  # type: ignore[no-untyped-def]
                moved = w.copy()
                moved[a] += h
                return _capacity(spec | {"load": moved.tolist()}, k)

            want.append(_richardson(lambda h: (at(h) - at(-h)) / (2 * h), 1e-4))
    got_, want_ = np.array(got), np.array(want)
    err = float(np.abs(got_ - want_).max()) / max(
        float(np.linalg.norm(want_)), 1e-2 * abs(r["directions"][k]["capacity"])
    )
    assert err <= 1e-4, (err, int(np.argmax(np.abs(got_ - want_))), got_, want_)


def test_evaluate_gives_each_capacity_and_the_score_its_block_in_python_the_cli_and_the_service(tmp_path):
    """The score's block is its weakest direction's, named; mirror axes tie (a kink), and say so."""
    import json
    import subprocess
    import sys

    from fastapi.testclient import TestClient
    from graspopt.service.app import app
    from graspopt.solver.quality.evaluate import evaluate
    from graspopt.solver.quality.models import EvaluateResult

    spec = example("allegro-power")
    want = evaluate(spec, gradients=True)
    weakest = want["weakest_direction"]
    assert want["score_gradients"]["direction"] == weakest
    entry = next(d for d in want["directions"] if d["name"] == weakest)
    assert {k: v for k, v in want["score_gradients"].items() if k != "direction"} == entry["gradients"]
    tie = evaluate(example("paper-4.4"), gradients=True)["score_gradients"]
    assert tie["direction"] is None and tie["reason"] == "directions +mz, -mz tie for the smallest capacity: a kink"
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    done = subprocess.run([sys.executable, "-m", "graspopt.cli", "evaluate", str(path), "--gradients"],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout)
    assert [d["gradients"] for d in got["directions"]] == [d["gradients"] for d in want["directions"]]
    with TestClient(app) as client:
        r = client.post("/v1/evaluate?gradients=true", json=spec)
        assert r.status_code == 200, r.text
        EvaluateResult.model_validate(r.json())
        assert r.json()["score_gradients"] == want["score_gradients"]
        assert "score_gradients" not in client.post("/v1/evaluate", json=spec).json()
