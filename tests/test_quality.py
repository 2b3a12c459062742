"""Grasp quality (docs/quality.md): load capacity and minimum friction against a cvxpy
formulation written here from the definitions, and the facts that must hold."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import cvxpy as cp
import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SpecError, parse_spec
from graspopt.solver.model.examples import example
from graspopt.solver.quality import evaluate
from graspopt.solver.quality.friction import MIN_SCALE, TOLERANCE
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tests.references import NoWord, held_constraints, reference_held, reference_min_friction
from tests.strategies import fingertip_specs, opposed, opposed_frictionless, solve_specs


def reference_capacity(spec: dict[str, Any], direction: np.ndarray, subspace: str) -> tuple[str, float | None]:
    """``max λ`` holding ``w0 + λ d`` (cvxpy): ``(status, λ*)``."""
    lam = cp.Variable()
    w0 = parse_spec(spec).wrench()
    cons, _ = held_constraints(spec, w0 + lam * direction, subspace)
    prob = cp.Problem(cp.Maximize(lam), cons + [lam >= 0])
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:  # the reference's own numerics: no comparison for this one
        return "solver_error", None
    return prob.status, None if lam.value is None else float(lam.value)


def _exact(spec: dict[str, Any]) -> dict[str, Any]:
    spec = copy.deepcopy(spec)
    spec.pop("friction_model", None)
    return spec


def _directions(draw: st.DrawFn) -> list[list[float]]:
    """Two random directions of a case, the zero ones left out (a case with none is skipped)."""
    rows = [[draw(st.integers(-4, 4)) / 4 for _ in range(6)] for _ in range(2)]
    rows = [r for r in rows if any(r)]
    assume(rows)
    return rows


def _lighter(spec: dict[str, Any], draw: st.DrawFn) -> dict[str, Any]:
    """The spec with its load scaled down (most random grasps do not hold a random 10 N load)."""
    k = draw(st.sampled_from([0.0, 0.1, 1.0]))
    load = spec["load"]
    return spec | {"load": {"force": [k * x for x in load["force"]], "moment": [k * x for x in load["moment"]]}}


def _evaluated(spec: dict[str, Any], data: st.DataObject) -> tuple[dict[str, Any], list[list[float]], dict[str, Any]]:
    """The spec with its load drawn lighter, a few directions drawn, and its evaluation along them."""
    spec = _lighter(spec, data.draw)
    rows = _directions(data.draw)
    return spec, rows, evaluate(spec, directions=rows)


@settings(max_examples=60, deadline=None)
@given(solve_specs(max_contacts=4), st.data())
def test_capacity_agrees_with_a_cvxpy_formulation(spec, data):
    spec, rows, out = _evaluated(_exact(spec), data)
    for subspace, block in (("active", out), ("internal", out["internal"])):
        if not block["base_load_held"]:
            continue
        for row, found in zip(rows, block["directions"], strict=True):
            status, lam = reference_capacity(spec, np.array(row), subspace)
            if found["unbounded"]:  # any multiple holds: try a large one
                far = parse_spec(spec).wrench() + 1e4 * np.array(row)
                assert reference_held(spec, subspace, load=far) is not False, (subspace, row, status, lam)
            elif found["capacity"] is not None and status == cp.OPTIMAL:
                cap = found["capacity"]
                if cap != pytest.approx(lam, rel=1e-5, abs=1e-6):
                    # two solvers' tolerances apart (seen: 642.1280 against the reference's 642.1214, both
                    # held): then the capacity must be held by the reference, and 1e-4 more must not be
                    w, d = parse_spec(spec).wrench(), np.array(row)
                    assert reference_held(spec, subspace, load=w + cap * d) is not False, (subspace, row, cap, lam)
                    beyond = w + (cap * (1 + 1e-4) + 1e-6) * d
                    assert reference_held(spec, subspace, load=beyond) is not True, (subspace, row, cap, lam)


#: How closely two capacities from different programs compare (relative, and absolute in N):
#: Clarabel's, at its default tolerances. On large capacities (10³–10⁴ N on random grasps) the
#: two solves part by up to ~1e-6 relative (seen: 7256.5993 against 7256.6081, 1.2e-6), more
#: when one comes from a set-up solver updated with new data and the other from a fresh one.
CAPACITY_ACCURACY = 1e-5


@settings(max_examples=60, deadline=None)
@given(solve_specs(max_contacts=4), st.data())
def test_active_capacity_never_exceeds_internal_capacity(spec, data):
    rows = _directions(data.draw)
    out = evaluate(_exact(spec), directions=rows)
    assert not out["base_load_held"] or out["internal"]["base_load_held"]
    for a, i in zip(out["directions"], out["internal"]["directions"], strict=True):
        if a["capacity"] is not None and i["capacity"] is not None:
            assert a["capacity"] <= i["capacity"] * (1 + CAPACITY_ACCURACY) + 1e-6
        if a["unbounded"]:
            assert i["unbounded"]


def _no_margin_no_minimum(spec: dict[str, Any]) -> dict[str, Any]:
    spec = _exact(spec)
    spec["objective"] = {"kind": "max_margin"}
    spec["limits"]["normal_force"] = [0.0, spec["limits"]["normal_force"][1]]
    return spec


@settings(max_examples=40, deadline=None)
@given(solve_specs(max_contacts=3), st.data())
def test_adding_a_contact_never_lowers_internal_capacity(spec, data):
    spec = _lighter(_no_margin_no_minimum(spec), data.draw)
    rows = _directions(data.draw)
    more = copy.deepcopy(spec)
    extra = copy.deepcopy(spec["contacts"][-1])
    extra |= {"name": "extra", "position": [data.draw(st.integers(-50, 50)) / 1000 for _ in range(3)]}
    extra["normal"] = [data.draw(st.sampled_from([-1.0, 1.0])), 0.5, 0.25]
    more["contacts"].append(extra)
    before = evaluate(spec, directions=rows)["internal"]
    after = evaluate(more, directions=rows)["internal"]
    if not before["base_load_held"]:
        return
    assert after["base_load_held"]
    for b, a in zip(before["directions"], after["directions"], strict=True):
        if b["unbounded"]:
            assert a["unbounded"]
        elif b["capacity"] is not None and not a["unbounded"]:
            assert a["capacity"] >= b["capacity"] * (1 - CAPACITY_ACCURACY) - 1e-6


def _with_load(spec: dict[str, Any], w: np.ndarray) -> dict[str, Any]:
    return spec | {"load": {"force": w[:3].tolist(), "moment": w[3:].tolist()}}


@settings(max_examples=40, deadline=None)
@given(solve_specs(max_contacts=4), st.data())
def test_the_load_at_capacity_holds_and_a_little_more_does_not(spec, data):
    spec, rows, out = _evaluated(_no_margin_no_minimum(spec), data)
    w0 = parse_spec(spec).wrench()
    for row, found in zip(rows, out["directions"], strict=True):
        lam = found["capacity"]
        if lam is None or lam < 1e-3 or lam > 1e4 or found["limit"]["kind"] == "equilibrium":
            continue
        at = solver.solve(_with_load(spec, w0 + lam * np.array(row)))
        assert at["status"] == "optimal", (row, lam, at["message"])
        assert at["margin"] is None or at["margin"] >= -1e-6 * max(1.0, lam), (row, lam, at["message"])
        above = solver.solve(_with_load(spec, w0 + lam * (1 + 1e-3) * np.array(row)))
        assert not above["holds"], (row, lam, above["message"])


@settings(max_examples=40, deadline=None)
@given(solve_specs(max_contacts=4))
def test_min_friction_is_where_cvxpy_starts_to_hold(spec):
    spec = _exact(spec)
    out = evaluate(spec, directions=[[0, 0, 1, 0, 0, 0]], min_friction=True)
    for subspace, found in (("active", out["min_friction"]), ("internal", out["min_friction"]["internal"])):
        k = found["scale"]
        if k is None:
            assert found["reason"] and reference_held(spec, subspace, 1024.0) is not True
            continue
        # κ* is within the tolerance of where the cvxpy formulation starts to hold
        assert reference_held(spec, subspace, k * (1 + TOLERANCE)) is not False
        if k > MIN_SCALE:
            assert reference_held(spec, subspace, k * (1 - 2 * TOLERANCE)) is not True
        elif k > 0:  # held down to the smallest scale tried, not without friction: an upper bound
            assert found["reason"] and reference_held(spec, subspace, 0.0) is not True
        else:  # κ* = 0: held with no tangential force and no torsion at all
            assert reference_held(spec, subspace, 0.0) is not False
        held = out["base_load_held"] if subspace == "active" else out["internal"]["base_load_held"]
        if held:
            assert k <= 1.0 + 1e-9


@settings(max_examples=20, deadline=None)
@given(fingertip_specs(), st.sampled_from(["soft_finger", "hard_finger", "mixed"]))
def test_min_friction_of_fingertips_is_the_reference_bisection(spec, models):
    """Five fingertips, soft (torsion in the cone), hard or mixed: κ* is the cvxpy bisection's to
    the tolerance, and 0 only where the load is held with no tangential force and no torsion."""
    if models != "soft_finger":
        for i, c in enumerate(spec["contacts"]):
            c["model"] = "hard_finger" if models == "hard_finger" or i % 2 else "soft_finger"
    out = evaluate(spec, directions=[[0, 0, 1, 0, 0, 0]], min_friction=True)
    for subspace, found in (("active", out["min_friction"]), ("internal", out["min_friction"]["internal"])):
        try:
            ref = reference_min_friction(spec, subspace, TOLERANCE)
        except NoWord:  # cvxpy's own solver failed on one of its programs
            continue
        # beyond 16 times the given (μ of 3 to 16) no hand has such friction, and both solvers'
        # answers on such wide cones are their tolerances' (seen: 25.0 against 384 on fingers
        # hypothesis put at one point)
        if any(k is not None and k > 16.0 for k in (ref, found["scale"])):
            continue
        if ref is None or found["scale"] is None:
            assert ref is None and found["scale"] is None, (subspace, ref, found)
        elif ref == 0.0 or found["scale"] == 0.0:
            assert ref == found["scale"] == 0.0, (subspace, ref, found)
        else:
            assert found["scale"] == pytest.approx(ref, rel=3 * TOLERANCE), (subspace, found)


def test_a_soft_finger_pinch_needs_friction_for_its_torsion():
    """Two soft fingers pinching along y under a moment about y: only torsion holds it, so the
    frictionless grasp (κ = 0) slips, and κ* is where κ γ f_n meets the moment."""
    contact = {"link": None, "model": "soft_finger", "friction": 0.5, "torsional_friction": 0.01,
               "compliance": {"linear": 1e-4, "angular": 0.1}}  # fmt: skip
    spec = {
        "contacts": [
            contact | {"name": "a", "position": [0, -0.05, 0], "normal": [0, 1, 0]},
            contact | {"name": "b", "position": [0, 0.05, 0], "normal": [0, -1, 0]},
        ],
        "load": {"moment": [0, 0.1, 0]},
        "limits": {"normal_force": [0, 10]},
    }
    found = evaluate(spec, directions=[[1, 0, 0, 0, 0, 0]], min_friction=True)["min_friction"]["internal"]
    # each finger takes half the moment: 0.05 N·m ≤ κ (0.01 m) (10 N), so κ* = 0.5
    assert found["scale"] == pytest.approx(0.5, rel=2 * TOLERANCE)
    assert found["reason"] is None


def test_a_squeeze_with_no_bound_meets_any_friction_and_says_so():
    """Two hard fingers holding a weight with no maximum normal force: every κ > 0 holds by
    squeezing harder, κ = 0 does not; the scale is the smallest tried, an upper bound."""
    spec = opposed([0, 0, -1], "hard_finger")
    found = evaluate(spec, directions=[[1, 0, 0, 0, 0, 0]], min_friction=True)["min_friction"]["internal"]
    assert found["scale"] == MIN_SCALE and "upper bound" in found["reason"]


def test_the_defective_gripper_pays_for_its_defectivity():
    """4.1 (preloaded) holds less along every axis than all internal forces free would promise."""
    out = evaluate(example("paper-4.1-preloaded"))
    assert out["base_load_held"] and out["internal"]["base_load_held"]
    assert out["score"] < 0.7 * out["internal"]["score"]
    for a, i in zip(out["directions"], out["internal"]["directions"], strict=True):
        assert a["capacity"] <= i["capacity"] * (1 + 1e-6)
    bare = evaluate(example("paper-4.1"), min_friction=True)
    assert not bare["base_load_held"] and bare["internal"]["base_load_held"]
    assert bare["score"] is None and "no capacity" in bare["message"]
    assert bare["min_friction"]["scale"] > 1.0 >= bare["min_friction"]["internal"]["scale"]


def test_the_finger_and_palm_show_their_own_gap():
    out = evaluate(example("paper-4.4"))
    assert out["score"] < out["internal"]["score"]
    weakest = next(r for r in out["directions"] if r["name"] == out["weakest_direction"])
    assert weakest["limited_by"].startswith("contact ") and len(weakest["joint_displacement"]) == 3


def test_a_direction_no_contact_resists_has_no_capacity_and_says_why():
    out = evaluate(opposed_frictionless([0, 0, 0]), directions=[[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]])
    sideways, pushed = out["directions"]
    assert sideways["capacity"] == 0.0 and "force along x" in sideways["limited_by"]
    # no joints and no preload: the load is shared, so contact a would have to pull at once
    assert pushed["capacity"] == 0.0 and pushed["limited_by"] == "contact a would pull"
    assert out["internal"]["directions"][1]["unbounded"] and out["internal"]["directions"][1]["capacity"] is None
    assert out["score"] == 0.0 == out["internal"]["score"]


def test_a_preload_buys_capacity_that_the_joints_cannot():
    squeezed = opposed_frictionless([0, 0, 0]) | {"current_forces": [10.0, 10.0]}
    (pushed,) = evaluate(squeezed, directions=[[0, 1, 0, 0, 0, 0]])["directions"]
    assert pushed["capacity"] == pytest.approx(20.0, rel=1e-6)  # a releases its 10 N at half the load


def test_a_force_limit_that_stops_the_load_is_named():
    spec = opposed_frictionless([0, 0, 0]) | {"limits": {"normal_force": [0, 40]}, "current_forces": [30.0, 30.0]}
    out = evaluate(spec, directions=[[0, 1, 0, 0, 0, 0]])
    (d,) = out["directions"]  # b carries 30 + λ/2 N
    assert d["capacity"] == pytest.approx(20.0, rel=1e-6)
    assert d["limit"]["contact"] == "b" and d["limit"]["kind"] == "normal_force_max"
    assert d["limited_by"] == "contact b reaches its maximum normal force 40 N"


def _reversed(spec: dict[str, Any]) -> dict[str, Any]:
    """The same grasp with its contacts (and their current forces) listed in reverse."""
    s = parse_spec(spec)
    out = copy.deepcopy(spec)
    out["contacts"] = spec["contacts"][::-1]
    if spec.get("current_forces") is not None:
        m = solver.grasp_matrices(s)
        out["current_forces"] = [x for b in m.blocks[::-1] for x in spec["current_forces"][b]]
    return out


def test_limits_that_bind_together_are_all_named_in_input_order():
    """The preloaded 4.1 gripper along −fy: c2 and c3 slip at once (they mirror each other),
    whichever the duals favour; in reversed input order the same two, in that order."""
    spec = example("paper-4.1-preloaded")
    for s, order in ((spec, ["c2", "c3"]), (_reversed(spec), ["c3", "c2"])):
        out = evaluate(s, directions=[[0, -1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0]])
        down, up = out["directions"]
        assert down["limited_by"] == f"contacts {order[0]} and {order[1]} slip"
        assert [e["contact"] for e in down["limits"]] == order and down["limit"] == down["limits"][0]
        assert {e["kind"] for e in down["limits"]} == {"margin"}
        assert up["limited_by"] == "contact c1 slips" and len(up["limits"]) == 1


def test_tied_weakest_directions_are_all_named():
    out = evaluate(example("paper-4.1-preloaded"))
    assert out["weakest_directions"] == ["+mz", "-mz"] and out["weakest_direction"] == "+mz"
    assert out["message"].startswith(f"capacity score {out['score']:.4g}, along +mz and -mz (contact c2 slips)")


def test_a_torque_bound_that_stops_the_load_names_the_joint():
    spec = example("paper-4.4")
    spec["limits"] = spec.get("limits", {}) | {"joint_torque": 0.5}
    out = evaluate(spec)
    limits = {r["limit"]["kind"] for r in out["directions"] if r["limit"]}
    assert limits & {"joint_torque_max", "joint_torque_min"}
    said = next(r["limited_by"] for r in out["directions"] if r["limit"] and r["limit"]["kind"].startswith("joint"))
    assert said.startswith("joint ") and "torque bound ±0.5 N·m" in said


def test_axes_scale_moments_by_the_length_scale():
    out = evaluate(example("paper-4.4"))
    L = out["length_scale"]
    assert [r["name"] for r in out["directions"]][:2] == ["+fx", "-fx"]
    assert out["directions"][6]["direction"] == [0, 0, 0, L, 0, 0]


def test_sampled_directions_are_seeded_and_unit_in_scaled_wrench():
    a = evaluate(example("paper-4.4"), directions={"sample": 5, "seed": 3})
    b = evaluate(example("paper-4.4"), directions={"sample": 5, "seed": 3})
    assert [r["direction"] for r in a["directions"]] == [r["direction"] for r in b["directions"]]
    L = a["length_scale"]
    for r in a["directions"]:
        v = np.array(r["direction"])
        assert np.linalg.norm(np.concatenate([v[:3], v[3:] / L])) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("directions", "field"),
    [
        ("sideways", "directions"),
        ({"sample": 0}, "directions"),
        ({"sample": 3, "seed": -1}, "directions"),
        ({"sample": 3, "colour": 1}, "directions"),
        ([[1, 0, 0]], "directions[0]"),
        ([[0, 0, 0, 0, 0, 0]], "directions[0]"),
        ([[1, 0, 0, 0, 0, "x"]], "directions[0]"),
        ([], "directions"),
    ],
)
def test_bad_directions_are_refused_naming_the_field(directions, field):
    with pytest.raises(SpecError) as err:
        evaluate(example("paper-4.4"), directions=directions)
    assert err.value.errors[0][0] == field


def test_the_cached_capacity_program_follows_the_base_load_and_the_preload():
    from graspopt.solver import cache

    spec = example("paper-4.1-preloaded")
    heavier = spec | {"load": {"force": [0, 0, -30.0]}}
    relaxed = spec | {"current_forces": [0.5 * x for x in spec["current_forces"]]}
    warm = [evaluate(s) for s in (spec, heavier, relaxed)]
    fresh = []
    for s in (spec, heavier, relaxed):
        cache.shared.clear()
        fresh.append(evaluate(s))
    for w, f in zip(warm, fresh, strict=True):
        # equal to the solver's accuracy (an updated solver keeps its first scaling of the data)
        assert [d["capacity"] for d in w["directions"]] == pytest.approx(
            [d["capacity"] for d in f["directions"]], rel=1e-7
        )
    assert warm[1]["score"] < warm[0]["score"] and warm[2]["score"] != warm[0]["score"]


def test_a_capacity_program_that_fails_scaled_is_tried_again_unscaled():
    """A hypothesis case (tests/cases/capacity-unbounded.json: four contacts, two bonded): with
    Clarabel's equilibration the second direction's program ended without an answer; once more
    without it, the grasp holds any multiple of it, as it holds the first."""
    case = json.loads((Path(__file__).parent / "cases" / "capacity-unbounded.json").read_text())
    found = evaluate(case["spec"], directions=case["directions"])["internal"]["directions"]
    assert [d["unbounded"] for d in found] == [True, True], [d["limited_by"] for d in found]


def test_a_hard_pinch_is_ranked_over_the_directions_it_resists():
    """Two hard fingers cannot resist spin about the pinch axis: the score is 0 for every such
    candidate, so each is also scored over the directions it resists, the others named."""
    from tests.test_solve import uncapped_pinch

    capped = uncapped_pinch(2.9, 0.5) | {"limits": {"normal_force": [0, 20]}}
    r = evaluate(capped)
    assert r["score"] == 0.0 and r["unresisted_directions"] == ["+mx", "-mx"]
    # along ±fz the jaws carry 2 μ f_max − W on top of the weight: 2·0.5·20 − 2.9 = 17.1 N
    assert r["resisted_score"] == pytest.approx(17.1, rel=1e-6)
    assert "over the directions it resists (no contact resists +mx and -mx): 17.1" in r["message"]
    stronger = evaluate(uncapped_pinch(2.9, 0.8) | {"limits": {"normal_force": [0, 20]}})
    assert stronger["score"] == 0.0 and stronger["resisted_score"] > r["resisted_score"]
    every = evaluate(example("paper-4.4"))
    assert every["unresisted_directions"] == [] and every["resisted_score"] == every["score"]


def test_evaluate_says_when_its_base_answer_leaves_the_linear_model():
    r = evaluate(example("paper-4.4"))
    assert r["base"]["validity"]["linear_model_ok"] is False
    assert r["message"].startswith("the base answer is outside the linear model (joint j1 moves 0.877 rad")
    assert "and the capacities are measured from it: capacity score" in r["message"]
    small = evaluate(example("paper-4.4-small-motion"))
    assert small["base"]["validity"]["linear_model_ok"] is True
    assert small["message"].startswith("capacity score")
