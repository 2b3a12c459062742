"""Preload design (docs/design.md): against a cvxpy formulation written here from the
definition, and checked the way a planner uses it, with ``solve``."""

from __future__ import annotations

import copy
from typing import Any

import cvxpy as cp
import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SpecError
from graspopt.solver.design import design_preload
from graspopt.solver.design.loads import loads_of
from graspopt.solver.model.examples import example
from graspopt.solver.results.margins import ROUND_OFF
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from tests.references import contact_constraints, grasp, load_force, solved
from tests.strategies import opposed_frictionless, solve_specs


def reference_design(spec: dict[str, Any], loads: np.ndarray) -> tuple[str, float | None]:
    """``max s_min`` over one preload ``s`` and every load's ``y_k`` (cvxpy)."""
    s, m, d = grasp(spec)
    s_min = cp.Variable()
    preload = d.P @ cp.Variable(d.p) if d.p else 0.0
    cons = []
    for w in loads:
        t, eq = load_force(d, m, w)
        t = t + preload
        if d.e:
            t = t + d.E @ cp.Variable(d.e)
        cons += eq + contact_constraints(s, m, t, s_min)
    prob = cp.Problem(cp.Maximize(s_min), cons)
    status = solved(prob)
    return status, None if s_min.value is None else float(s_min.value)


def _plain(spec: dict[str, Any], draw: st.DrawFn) -> dict[str, Any]:
    """Exact cones, max_margin, a few loads around the spec's own."""
    spec = copy.deepcopy(spec)
    spec.pop("friction_model", None)
    spec["objective"] = {"kind": "max_margin"}
    return spec


def _loads(draw: st.DrawFn) -> list[list[float]]:
    k = draw(st.integers(1, 4))
    return [[draw(st.integers(-8, 8)) / 4 for _ in range(3)] + [0.0, 0.0, 0.0] for _ in range(k)]


def _designed(spec: dict[str, Any], data: st.DataObject) -> tuple[dict[str, Any], list[list[float]], dict[str, Any]]:
    """A drawn spec made plain, a few loads drawn, and the preload designed for them."""
    spec = _plain(spec, data.draw)
    loads = _loads(data.draw)
    return spec, loads, design_preload(spec, loads)


@settings(max_examples=50, deadline=None)
@given(solve_specs(max_contacts=4), st.data())
def test_the_design_agrees_with_a_cvxpy_formulation(spec, data):
    spec, loads, r = _designed(spec, data)
    status, worst = reference_design(spec, np.array(loads))
    if r["status"] == "optimal" and status == cp.OPTIMAL:
        assert r["worst_margin"] == pytest.approx(worst, rel=1e-5, abs=1e-6)
    elif r["status"] == "infeasible":
        assert status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE, "solver_error")
        assert r["message"].startswith(("no preload holds every load", "each load alone"))


@settings(max_examples=40, deadline=None)
@given(solve_specs(max_contacts=4), st.data())
def test_solve_with_the_designed_preload_reaches_each_design_margin(spec, data):
    spec, loads, r = _designed(spec, data)
    assume(r["status"] == "optimal")
    held = r["preload"]["current_forces"]
    # the solver's accuracy on forces of the preload's size: two bonded contacts side by side can
    # squeeze each other with 5e4 N that no limit bounds, and a 4 N margin is then known to ~1e-5 N
    accuracy = ROUND_OFF * max(1.0, float(np.abs(held).max(initial=0.0)))
    margins = []
    for w, entry in zip(loads, r["loads"], strict=True):
        alone = solver.solve(spec | {"load": {"force": w[:3], "moment": w[3:]}, "current_forces": held})
        assert alone["status"] == entry["status"]
        if alone["margin"] is not None:
            assert alone["margin"] >= r["worst_margin"] - 1e-6 * max(1.0, abs(r["worst_margin"])) - accuracy
            assert alone["margin"] == pytest.approx(entry["margin"], rel=1e-6, abs=1e-7)
            margins.append(alone["margin"])
    if margins and len(margins) == len(loads):  # exactly the worst one, on the hardest load
        assert min(margins) == pytest.approx(r["worst_margin"], rel=1e-5, abs=1e-6 + accuracy)
        hardest = next(e for e in r["loads"] if e["name"] == r["hardest_load"])
        assert hardest["margin"] == pytest.approx(min(margins), rel=1e-6, abs=1e-7)


@settings(max_examples=40, deadline=None)
@given(solve_specs(max_contacts=4), st.data())
def test_the_gain_over_the_current_preload_is_never_negative(spec, data):
    spec = _plain(spec, data.draw)
    s, _, d = grasp(spec)
    if d.p:  # a current preload of some size, along the preload directions
        spec["current_forces"] = (d.P @ np.linspace(-1.0, 1.0, d.p)).tolist()
    r = design_preload(spec, _loads(data.draw))
    if r["gain"] is not None:
        assert r["gain"] >= 0.0
        assert r["worst_margin"] >= r["current_preload_worst_margin"] - 1e-6


def test_with_no_preload_the_design_is_independent_solves():
    """A finger pinching against the palm: its one internal force (the squeeze) is active, p = 0."""
    spec = {
        "reference_point": [0.08, 0, 0],  # on the line of the two contacts: forces make no moment about it
        "joints": [
            {"name": "j1", "axis": [0, 0, 1], "origin": [0, 0, 0], "stiffness": 10.0},
            {"name": "j2", "axis": [0, 0, 1], "origin": [0.05, 0, 0], "parent": "j1", "stiffness": 10.0},
            {"name": "j3", "axis": [1, 0, 0], "origin": [0.05, 0, 0], "parent": "j2", "stiffness": 10.0},
        ],
        "contacts": [
            {"name": "tip", "link": "j3", "position": [0.08, 0.02, 0], "normal": [0, -1, 0], "model": "hard_finger",
             "friction": 0.6, "compliance": {"linear": 1e-4, "angular": 0.1}},
            {"name": "palm", "link": None, "position": [0.08, -0.02, 0], "normal": [0, 1, 0], "model": "hard_finger",
             "friction": 0.6, "compliance": {"linear": 1e-4, "angular": 0.1}},
        ],
        "limits": {"normal_force": [0, 50]},
    }  # fmt: skip
    assert solver.analyse(spec)["p"] == 0
    loads = [[0, 0, -2.0, 0, 0, 0], [1.0, 0, -1.0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]
    r = design_preload(spec, loads)
    solves = [solver.solve(spec | {"load": {"force": w[:3], "moment": w[3:]}}) for w in loads]
    assert r["worst_margin"] == pytest.approx(min(x["margin"] for x in solves), rel=1e-6)
    assert [e["margin"] for e in r["loads"]] == pytest.approx([x["margin"] for x in solves], rel=1e-6)
    assert r["preload"]["s"] == [] and r["gain"] == pytest.approx(0.0, abs=1e-6)


def test_the_gripper_held_in_every_orientation_needs_the_designed_preload():
    """4.1 with its weight over 24 orientations: the current preload (none) fails, the designed one holds."""
    r = design_preload(example("paper-4.1"), {"weight": 9.81, "sample": 24, "seed": 1})
    assert r["status"] == "optimal" and r["worst_margin"] > 0
    assert r["current_preload_worst_margin"] < 0 < r["gain"]
    assert all(e["holds"] for e in r["loads"]) and len(r["loads"]) == 24
    assert "holds every load" in r["message"]


def test_min_preload_keeps_the_margin_with_less_preload():
    loads = {"weight": 9.81, "sample": 12, "seed": 2}
    best = design_preload(example("paper-4.1"), loads)
    least = design_preload(example("paper-4.1"), loads, objective="min_preload", margin=1.0)
    assert least["status"] == "optimal"
    assert least["worst_margin"] == pytest.approx(1.0, rel=1e-4)
    assert all(e["margin"] >= 1.0 - 1e-6 for e in least["loads"])
    s, m, d = grasp(example("paper-4.1"))

    def normal_sum(forces: list[float]) -> float:
        t = np.asarray(forces)
        return sum(float(m.normals[i] @ t[m.blocks[i]][:3]) for i in range(len(s.contacts)))

    assert normal_sum(least["preload"]["forces"]) < normal_sum(best["preload"]["forces"])


def test_orientations_as_matrices_and_quaternions_agree():
    R = Rotation.from_euler("xyz", [30, -20, 45], degrees=True)
    as_matrix, _ = loads_of({"weight": 2.0, "orientations": [R.as_matrix().tolist()]})
    as_quat, _ = loads_of({"weight": 2.0, "orientations": [R.as_quat(scalar_first=True).tolist()]})
    assert as_matrix == pytest.approx(as_quat)
    assert as_matrix[0][:3] == pytest.approx(R.inv().apply([0, 0, -2.0]))
    assert np.linalg.norm(as_matrix[0][:3]) == pytest.approx(2.0)


def test_a_quaternion_typed_to_six_digits_is_normalised_and_one_further_off_says_how_far():
    half = 0.5**0.5  # a quarter turn about x: [cos 45°, sin 45°, 0, 0]
    near = [round(half, 6), round(half, 6), 0.0, 0.0]  # norm 1 − 4e-7
    exact, _ = loads_of({"weight": 2.0, "orientations": [[half, half, 0.0, 0.0]]})
    typed, _ = loads_of({"weight": 2.0, "orientations": [near]})
    assert typed == pytest.approx(exact, abs=1e-12)
    with pytest.raises(SpecError, match=r"loads.orientations\[0\]: .* must have norm 1 to 1e-06, got 1.000004552"):
        loads_of({"weight": 2.0, "orientations": [[0.70711, 0.70711, 0.0, 0.0]]})


def test_an_unbalanced_load_is_named():
    spec = {
        "contacts": [
            {"name": "a", "position": [0, -0.05, 0], "normal": [0, 1, 0], "model": "frictionless", "link": None,
             "compliance": {"linear": 1e-4, "angular": 0.1}},
            {"name": "b", "position": [0, 0.05, 0], "normal": [0, -1, 0], "model": "frictionless", "link": None,
             "compliance": {"linear": 1e-4, "angular": 0.1}},
        ]
    }  # fmt: skip
    r = design_preload(spec, [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]])
    assert r["status"] == "unbalanced" and r["message"].startswith("load 1: the load cannot be balanced")


def test_a_load_no_preload_can_hold_is_named():
    spec = opposed_frictionless([0, 0, 0]) | {"limits": {"normal_force": [0, 40]}}
    r = design_preload(spec, [[0, 1.0, 0, 0, 0, 0], [0, 100.0, 0, 0, 0, 0]])  # b would need 50 N + a's pull
    assert r["status"] == "infeasible"
    assert r["message"].startswith("no preload holds every load: load 1:") and "load 0" not in r["message"]
    assert "contact" in r["message"] and "40 N" in r["message"]


def test_loads_that_need_different_preloads_are_said_to():
    """4.1 with 5 N contacts: each load alone has a preload, no one preload serves both (e = 1)."""
    spec = example("paper-4.1") | {"limits": {"normal_force": [0, 5]}}
    r = design_preload(spec, [[0, 0, -1.0, 0, 0, 0], [0, -200.0, 0, 0, 0, 0]])
    assert r["status"] == "infeasible" and r["message"].startswith("each load alone can be held")
    for w in ([0, 0, -1.0, 0, 0, 0], [0, -200.0, 0, 0, 0, 0]):
        assert design_preload(spec, [w])["status"] == "optimal"


@pytest.mark.parametrize(
    ("loads", "field"),
    [
        ([], "loads"),
        ([[1, 2, 3]], "loads[0]"),
        ([{"force": [1, 2]}], "loads[0]"),
        ({"weight": -1, "sample": 3}, "loads.weight"),
        ({"weight": 1, "sample": 0}, "loads.sample"),
        ({"weight": 1, "sample": 2, "seed": -4}, "loads.seed"),
        ({"weight": 1, "orientations": [[1, 0, 0, 0.5]]}, "loads.orientations[0]"),
        ({"weight": 1, "orientations": [[[1, 0, 0], [0, 1, 0], [0, 0, -1]]]}, "loads.orientations[0]"),
        ({"weight": 1, "orientations": [], "sample": 3}, "loads"),
        ("sideways", "loads"),
    ],
)
def test_bad_loads_are_refused_naming_the_field(loads, field):
    with pytest.raises(SpecError) as err:
        design_preload(example("paper-4.1"), loads)
    assert err.value.errors[0][0] == field


def test_bad_options_are_refused_naming_the_field():
    with pytest.raises(SpecError) as err:
        design_preload(example("paper-4.1"), [[0] * 6], objective="cheapest")
    assert err.value.errors[0][0] == "objective"
    with pytest.raises(SpecError) as err:
        design_preload(example("paper-4.1"), [[0] * 6], objective="min_preload")
    assert err.value.errors[0][0] == "margin"


def _two_jaws(displacement: float) -> dict[str, Any]:
    """A parallel jaw (two prismatic jaws, 4000 N/m servos, soft pads) holding a box by squeezing;
    its only preload is a twist of the pads about the line between them, which lifts nothing."""
    pad = {"model": "soft_finger", "friction": 0.5, "torsional_friction": 0.005,
           "compliance": {"linear": 1e-5, "angular": 0.01}}  # fmt: skip
    return {
        "joints": [
            {"name": "jaw_left", "type": "prismatic", "axis": [0, 1, 0], "origin": [0, -0.03, 0], "stiffness": 4000},
            {"name": "jaw_right", "type": "prismatic", "axis": [0, -1, 0], "origin": [0, 0.03, 0], "stiffness": 4000},
        ],
        "contacts": [
            pad | {"name": "left", "link": "jaw_left", "position": [0, -0.03, 0], "normal": [0, 1, 0]},
            pad | {"name": "right", "link": "jaw_right", "position": [0, 0.03, 0], "normal": [0, -1, 0]},
        ],
        "load": {"force": [0, 0, -20]},
        "limits": {"joint_displacement": displacement},
    }


def test_a_load_no_preload_can_hold_within_a_displacement_bound_names_that_bound():
    """20 N lifted needs each jaw to close 5.2 mm, past the 5 mm bound: the design names that bound
    in solve's words, not 'no one preload meets the limits for all of them'."""
    spec = _two_jaws(0.005)
    r = design_preload(spec, [[0, 0, -20, 0, 0, 0], [0, 0, 20, 0, 0, 0]], objective="min_preload", margin=0.0)
    assert r["status"] == "infeasible"
    alone = solver.solve(spec | {"objective": {"kind": "min_force", "margin": 0.0}})
    assert alone["status"] == "infeasible" and "jaw_left would have to move +0.0052 m" in alone["message"]
    blocked = alone["message"].removeprefix("the hard limits cannot all hold: ")
    assert r["message"] == f"no preload holds every load: load 0: {blocked}; load 1: {blocked}"
    # with room to move, the same design holds both loads
    assert (
        design_preload(_two_jaws(0.01), [[0, 0, -20, 0, 0, 0]], objective="min_preload", margin=0.0)["status"]
        == "optimal"
    )


@pytest.mark.parametrize("given", [[], [[0, 0, -1, 0, 0, 0]] * 257, "weight"])
def test_a_wrong_list_of_loads_names_every_form_of_loads(given):
    with pytest.raises(SpecError) as err:
        loads_of(given)
    ((field, message),) = err.value.errors
    assert field == "loads" and '{"weight": W, "orientations": [...]}' in message
    assert '{"weight": W, "sample": n, "seed": s}' in message


def test_mirror_loads_that_tie_as_the_hardest_are_both_named():
    """The 4.1 gripper is mirror-symmetric about its y-z plane: ±x loads are equally hard."""
    r = design_preload(example("paper-4.1-preloaded"), [[1, 0, -9.81, 0, 0, 0], [-1, 0, -9.81, 0, 0, 0]])
    assert r["status"] == "optimal" and r["hardest_loads"] == ["load 0", "load 1"]
    assert r["hardest_load"] == "load 0" and "at load 0 and load 1" in r["message"]
