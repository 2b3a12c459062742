"""Answers a planner can act on (docs/results.md, validity): displacement limits, URDF joint limits,
the validity report, one sentence per status, round-off hygiene and strict input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SpecError
from graspopt.solver.model.examples import example
from graspopt.solver.results.messages import message
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import edited, solve_specs

SOLVER_TOL = 1e-6  # Clarabel's answers meet their constraints to about this [rad, m]


def _limited(spec: dict, **limits) -> dict:
    return spec | {"limits": spec.get("limits", {}) | limits}


# --- displacement limits -------------------------------------------------------


@settings(max_examples=100)
@given(solve_specs(), st.sampled_from([0.2, 0.05]))
def test_joint_displacement_bound_holds_on_random_grasps(spec, bound):
    r = solver.solve(_limited(spec, joint_displacement=bound))
    if r["status"] == "optimal":
        assert np.all(np.abs(r["joint_displacement"]) <= bound + SOLVER_TOL)
    elif r["status"] == "infeasible":
        assert r["infeasibility"], r["message"]


@settings(max_examples=60)
@given(solve_specs(), st.sampled_from([0.2, 0.02]))
def test_displacement_limits_agree_with_the_cvxpy_reference(spec, bound):
    spec = _limited(spec, joint_displacement=bound, object_displacement={"rotation": bound, "translation": 0.002})
    fast, ref = solver.solve(spec), solver.solve(spec | {"solver": "cvxpy"})
    if fast["status"] == ref["status"] == "optimal":
        assert fast["objective"]["value"] == pytest.approx(ref["objective"]["value"], rel=1e-4, abs=1e-4)


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4"])
def test_joint_displacement_bound_holds_on_the_paper_examples(name):
    r = solver.solve(_limited(example(name), joint_displacement=0.2))
    assert r["status"] == "optimal"
    assert np.all(np.abs(r["joint_displacement"]) <= 0.2 + SOLVER_TOL)
    assert r["validity"]["max_joint_displacement"] <= 0.2 + SOLVER_TOL


def test_per_joint_bounds_and_object_bounds_hold():
    spec = _limited(example("paper-4.4"), joint_displacement=[0.05, 0.1, 0.2], object_displacement={"rotation": 0.05})
    r = solver.solve(spec)
    assert r["status"] == "optimal"
    assert np.all(np.abs(r["joint_displacement"]) <= np.array([0.05, 0.1, 0.2]) + SOLVER_TOL)
    assert np.all(np.abs(r["object_displacement"][3:]) <= 0.05 + SOLVER_TOL)
    assert r["validity"]["linear_model_ok"] is True
    assert "outside the linear model" not in r["message"]


def test_a_displacement_bound_that_blocks_names_the_joint_and_the_amount():
    # every contact must press with 20 N: the joints have to move, more than 0.01 rad
    spec = _limited(example("paper-4.4"), normal_force=[20.0, 100.0], joint_displacement=0.01)
    r = solver.solve(spec)
    assert r["status"] == "infeasible" and not r["holds"]
    entries = [e for e in r["infeasibility"] if e["kind"].startswith("joint_displacement")]
    assert entries
    for e in entries:
        assert e["joint"] in ("j1", "j2", "j3") and e["unit"] == "rad" and e["violation"] > 0
        sign = 1 if e["kind"].endswith("max") else -1
        assert e["message"] == (
            f"joint {e['joint']} would have to move {sign * (0.01 + e['violation']):+.4g} rad, beyond the maximum ±0.01 rad"
        )
    assert entries[0]["message"] in r["message"]


def test_an_object_displacement_bound_that_blocks_is_named():
    # the gripper's one joint squeezes c1 against the palm, which moves the object along y; its
    # weight sinks it along z on the contacts' springs, whatever the joint does
    spec = _limited(example("paper-4.1"), normal_force=[3.0, 100.0], object_displacement={"translation": 1e-6})
    r = solver.solve(spec)
    assert r["status"] == "infeasible"
    along_y, along_z = [e for e in r["infeasibility"] if e["kind"].startswith("object_translation")]
    for entry, axis in ((along_y, "y"), (along_z, "z")):
        assert entry["constraint"] == "limits.object_displacement.translation"
        assert entry["message"].startswith("the object would have to move ")
        assert entry["message"].endswith(f" m along {axis}, beyond the maximum ±1e-06 m")
    sink = r["object_displacement_parts"]["load"][2]
    assert sink < 0 and along_z["violation"] == pytest.approx(-sink - 1e-6, rel=1e-5)  # the diagnosis LP's accuracy


def test_displacement_limits_do_not_apply_with_every_internal_force_free():
    r = solver.solve(_limited(example("paper-4.4"), joint_displacement=1e-6), subspace="internal")
    assert r["status"] == "optimal" and r["joint_displacement"] is None
    assert r["validity"]["linear_model_ok"] is None


# --- the URDF's joint limits ---------------------------------------------------

pin = pytest.importorskip("pinocchio")


def _urdf_limits() -> tuple[list[str], np.ndarray, np.ndarray]:
    from graspopt.solver.kinematics.urdf import model_of, urdf_text

    model = model_of(urdf_text("graspopt:allegro_right_hand"))
    names = [model.names[i] for i in range(1, model.njoints)]
    idx = [model.joints[i].idx_q for i in range(1, model.njoints)]
    return names, model.lowerPositionLimit[idx], model.upperPositionLimit[idx]


@settings(max_examples=15)
@given(st.lists(st.floats(0.05, 0.95), min_size=16, max_size=16))
def test_urdf_joint_limits_hold_at_random_configurations(fractions):
    names, lower, upper = _urdf_limits()
    q = lower + np.array(fractions) * (upper - lower)
    spec = example("allegro-power")
    spec["robot"]["configuration"] = dict(zip(names, q.tolist(), strict=True))
    r = solver.solve(spec)
    assert r["status"] in ("optimal", "infeasible")
    if r["status"] == "optimal":
        order = r["analysis"]["joint_names"]
        dq = dict(zip(order, r["joint_displacement"], strict=True))
        reached = q + np.array([dq[n] for n in names])
        assert np.all(reached >= lower - SOLVER_TOL) and np.all(reached <= upper + SOLVER_TOL)


def test_the_shipped_power_grasp_respects_the_urdf_and_ignore_turns_it_off():
    names, lower, upper = _urdf_limits()
    spec = example("allegro-power")
    q = np.array([spec["robot"]["configuration"].get(n, 0.0) for n in names])
    r = solver.solve(spec)
    assert r["status"] == "optimal"
    dq = dict(zip(r["analysis"]["joint_names"], r["joint_displacement"], strict=True))
    reached = q + np.array([dq[n] for n in names])
    assert np.all(reached >= lower - SOLVER_TOL) and np.all(reached <= upper + SOLVER_TOL)
    free = solver.solve(edited(spec, "robot.joint_limits", "ignore"))
    dq = dict(zip(free["analysis"]["joint_names"], free["joint_displacement"], strict=True))
    reached = q + np.array([dq[n] for n in names])
    assert np.any(reached < lower - 1e-3) or np.any(reached > upper + 1e-3)
    assert free["margin"] >= r["margin"] - 1e-6  # fewer limits never do worse


def test_a_urdf_limit_that_blocks_names_the_joint_and_its_limit():
    from tests.test_urdf import paper_44_as_urdf

    spec = paper_44_as_urdf()
    spec["robot"]["urdf"] = spec["robot"]["urdf"].replace('lower="-3" upper="3"', 'lower="-0.01" upper="0.02"')
    spec["limits"] = {"normal_force": [20.0, 100.0]}  # the joints must squeeze, further than the stops allow
    r = solver.solve(spec)
    assert r["status"] == "infeasible"
    entries = [e for e in r["infeasibility"] if e["kind"].startswith("joint_position")]
    assert entries, r["message"]
    for e in entries:
        assert e["constraint"] == "robot.joint_limits" and e["joint"] in ("j1", "j2", "j3")
        edge, limit = ("upper", 0.02) if e["kind"].endswith("max") else ("lower", -0.01)
        assert e["message"].startswith(f"joint {e['joint']} would have to reach ")
        assert e["message"].endswith(f"beyond its URDF {edge} limit {limit:.4g} rad")
    assert solver.solve(edited(spec, "robot.joint_limits", "ignore"))["status"] == "optimal"


# --- the validity report -------------------------------------------------------


def test_validity_recomputes_from_the_displacements():
    for name in ("paper-4.1", "paper-4.4", "allegro-power"):
        r = solver.solve(example(name))
        v = r["validity"]
        # what moves: the joints' motion (their servos' compliance is known) and the whole object
        dq, du = np.abs(r["joint_motion"]), np.abs(r["object_displacement"])
        assert v["joints_judged"] == "motion"
        assert v["max_joint_displacement"] == pytest.approx(dq.max())  # all revolute here
        assert v["max_object_translation"] == pytest.approx(du[:3].max())
        assert v["max_object_rotation"] == pytest.approx(du[3:].max())
        rot, trans = v["thresholds"]["rotation"], v["thresholds"]["translation"]
        assert trans == pytest.approx(0.1 * r["analysis"]["length_scale"])
        slack = 1 + 1e-6  # validity.SLACK: a displacement at its threshold to the solver's accuracy is within it
        ok = bool(dq.max() <= rot * slack and du[3:].max() <= rot * slack and du[:3].max() <= trans * slack)
        assert v["linear_model_ok"] is ok
        assert bool(v["warnings"]) is not ok


def test_the_paper_numbers_leave_the_linear_model_and_say_so_first():
    r = solver.solve(example("paper-4.4"))
    assert r["holds"]  # the model's verdict stands
    assert r["validity"]["linear_model_ok"] is False
    # j1's set-point turns 1.03 rad, of which its servo's spring takes 0.16; the load turns the
    # object 0.0103 rad more than the joints do
    assert r["joint_displacement"][0] == pytest.approx(-1.035, abs=1e-3)
    assert r["message"].startswith("outside the linear model: joint j1 moves 0.877 rad (small: ≤ 0.1 rad)")
    assert "the object rotates 0.745 rad about x" in r["message"]
    from graspopt.cli.tables import solve_table

    first = solve_table(solver.parse_spec(example("paper-4.4")), r).splitlines()[0]
    assert "OUTSIDE THE LINEAR MODEL" in first


def test_the_shipped_small_motion_example_stays_inside_the_linear_model():
    r = solver.solve(example("paper-4.4-small-motion"))
    assert r["status"] == "optimal" and r["holds"]
    assert r["validity"]["linear_model_ok"] is True and r["validity"]["warnings"] == []
    # max_margin evens out c1 and c2: both are named
    assert r["message"] == "the grasp holds: worst margin 2.842 N, at c1 and c2"


def test_thresholds_come_from_the_spec():
    r = solver.solve(example("paper-4.4") | {"linear_model": {"max_rotation": 2.0, "max_translation": 0.01}})
    assert r["validity"]["thresholds"] == {"rotation": 2.0, "translation": 0.01}
    assert r["validity"]["linear_model_ok"] is True


def test_prismatic_joints_are_reported_in_metres():
    spec = example("paper-4.1")
    spec["joints"][0] |= {"type": "prismatic", "axis": [0, 1, 0], "stiffness": 5000.0}
    r = solver.solve(spec)
    v = r["validity"]
    assert v["max_joint_displacement"] == 0.0
    assert v["max_prismatic_displacement"] == pytest.approx(abs(r["joint_motion"][0]))
    assert abs(r["joint_motion"][0]) < abs(r["joint_displacement"][0])  # the servo's spring takes the rest


# --- one sentence per status ---------------------------------------------------


def _comp() -> dict:
    return {"linear": 1e-4, "angular": 0.1}


def _two_fingers(model: str = "hard_finger") -> dict:
    """Two hard fingers squeezing along y: the object can rotate about the y axis."""
    c = {"model": model, "friction": 0.5, "compliance": _comp(), "link": None}
    return {
        "contacts": [
            c | {"name": "a", "position": [0, -0.05, 0], "normal": [0, 1, 0]},
            c | {"name": "b", "position": [0, 0.05, 0], "normal": [0, -1, 0]},
        ]
    }


def test_an_unbalanced_moment_is_named_in_words():
    r = solver.solve(_two_fingers() | {"load": {"moment": [0, 0.5, 0]}})
    assert r["status"] == "unbalanced" and not r["holds"]
    assert r["message"] == (
        "the load cannot be balanced: its moment about y, 0.5 N·m, has no contact to resist it: "
        "the object can rotate about y through the reference point"
    )
    assert r["margin"] is None and r["objective"]["value"] is None


def test_each_status_has_its_own_sentence():
    holds = solver.solve(example("paper-4.4"))["message"]
    slips = solver.solve(example("paper-4.1"))["message"]
    bonded = solver.solve(_two_fingers("complete"))["message"]
    capped = solver.solve(example("paper-4.1-capped"))["message"]
    unbounded = solver.solve(_limited(example("paper-4.4"), normal_force=[0.0, None]))["message"]
    unbalanced = solver.solve(_two_fingers() | {"load": {"moment": [0, 0.5, 0]}})["message"]
    failed = message("solver_error", False, None, None, [])
    assert holds.endswith("the grasp holds: worst margin 34.66 N, at c2 and c3")
    assert slips == "the grasp slips: c2 slips first (margin -3.964 N)"
    assert bonded == "no contact has a friction limit (all are complete contacts)"
    assert capped.startswith("the hard limits cannot all hold: contact c2 would have to pull with")
    assert unbounded.startswith("the grasp holds: its margin grows without bound as the hand squeezes harder")
    assert unbalanced.startswith("the load cannot be balanced:")
    assert failed == "the solver failed; the forces shown are the current ones"
    assert len({holds, slips, bonded, capped, unbounded, unbalanced, failed}) == 7


# --- round-off hygiene ---------------------------------------------------------


def _numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _numbers(v)
    elif isinstance(obj, float):
        yield obj


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.1-preloaded", "paper-4.2", "paper-4.3", "paper-4.4"])
def test_no_negative_zeros_and_no_round_off_entries(name):
    r = solver.solve(example(name), bases=True)
    r.pop("solver")
    for x in _numbers(r):
        assert not (x == 0.0 and math.copysign(1.0, x) < 0), "negative zero"
    for row in r["analysis"]["E"] + r["analysis"]["P"]:
        assert all(x == 0.0 or abs(x) > 1e-10 for x in row), row
    for c in r["contacts"]:
        assert c["normal_force"] == 0.0 or abs(c["normal_force"]) > 1e-6


def test_a_contact_at_the_edge_of_its_cone_shows_zero_normal_force():
    r = solver.solve(example("paper-4.1"))
    (c2,) = [c for c in r["contacts"] if c["name"] == "c2"]
    assert c2["normal_force"] == 0.0


def test_tied_weakest_contacts_are_all_named_in_input_order():
    r = solver.solve(example("paper-4.1-preloaded"))
    margins = {c["name"]: c["margin"] for c in r["contacts"]}
    assert margins["c2"] == pytest.approx(margins["c3"], rel=1e-6)
    assert r["weakest_contact"] == "c2" and r["weakest_contacts"] == ["c2", "c3"]
    assert r["message"] == f"the grasp holds: worst margin {r['margin']:.4g} N, at c2 and c3"
    spec = example("paper-4.1-preloaded")
    m = solver.grasp_matrices(solver.parse_spec(spec))
    flipped = spec | {
        "contacts": spec["contacts"][::-1],
        "current_forces": [x for b in m.blocks[::-1] for x in spec["current_forces"][b]],
    }
    assert solver.solve(flipped)["weakest_contacts"] == ["c3", "c2"]


# --- strict input --------------------------------------------------------------


def _refused(spec) -> str:
    with pytest.raises(SpecError) as info:
        solver.parse_spec(spec)
    return str(info.value)


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("load.force", [0, 0, "-4.9"], "load.force[2]"),
        ("contacts.0.friction", "0.5", "contacts[0].friction"),
        ("joints.0.stiffness", True, "joints[0].stiffness"),
        ("limits.joint_torque", "5", "limits.joint_torque"),
        ("friction_model", {"kind": "pyramid", "facets": "8"}, "friction_model.facets"),
    ],
)
def test_numbers_must_be_numbers(path, value, field):
    assert _refused(edited(example("paper-4.1"), path, value)).startswith(f"{field}: ")


def test_json_text_with_a_string_number_is_refused_too():
    text = json.dumps(edited(example("paper-4.1"), "load.force", [0, 0, "-4.9"]))
    assert _refused(text).startswith("load.force[2]: ")


def test_a_contact_must_say_where_it_is():
    spec = example("paper-4.1")
    del spec["contacts"][1]["link"]
    assert _refused(spec) == "contacts[1].link: required in the geometry and URDF forms (null = the base or palm)"
    spec = example("allegro-power")
    del spec["contacts"][0]["link"]
    assert _refused(spec).startswith("contacts[0].link: required")


def test_control_characters_in_names_are_refused():
    assert _refused(edited(example("paper-4.1"), "contacts.0.name", "c\x001")).startswith(
        "contacts[0].name: must not contain control characters"
    )


def test_bound_lists_are_checked_against_the_joints():
    spec = _limited(example("paper-4.4"), joint_displacement=[0.1, 0.2])
    assert "limits.joint_displacement: expected 1 or 3 bounds, got 2" in _refused(spec)
    spec = _limited(example("paper-4.4"), joint_displacement=0.0)
    assert _refused(spec).startswith("limits.joint_displacement[0]: Input should be greater than 0")


# --- the spec's physical checks --------------------------------------------------


def test_jaws_with_flipped_normals_are_told_to_check_the_spec():
    """Two jaws whose normals point out of the box: the model still "holds" (it squeezes by
    opening), and the result says first that the normals point away."""
    from tests.test_motion import parallel_jaw

    spec = parallel_jaw([0.0, 0.0, -9.81])
    assert solver.solve(spec)["checks"] == []
    for c in spec["contacts"]:
        c["normal"] = [-x for x in c["normal"]]
    r = solver.solve(spec)
    assert [c["field"] for c in r["checks"]] == ["contacts[0].normal", "contacts[1].normal"]
    assert "normal points away from the object" in r["checks"][0]["message"]
    assert r["message"].startswith("check the spec (contacts[0].normal and contacts[1].normal; see checks)")
    from graspopt.cli.tables import solve_table

    first = solve_table(solver.parse_spec(spec), r).splitlines()
    assert first[0].startswith("grasp parallel jaw: CHECK THE SPEC, ") and first[1].startswith("  ! contacts[0].normal")


def test_positions_typed_in_mm_are_asked_about():
    from tests.strategies import in_millimetres

    r = solver.solve(in_millimetres(example("paper-4.4")))
    (check,) = r["checks"]
    assert check["field"] == "contacts[].position"
    assert check["message"].startswith("the grasp's length scale is 22.3 m, far beyond a hand's or a robot's: are the "
                                       "positions in mm?")  # fmt: skip
    assert "translation threshold (0.1 × length scale = 2.23 m)" in check["message"]
    assert solver.solve(example("paper-4.4"))["checks"] == []


@pytest.mark.parametrize(
    "name", ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4", "allegro-power", "allegro-fingertip"]
)
def test_the_shipped_grasps_pass_their_checks(name):
    assert solver.solve(example(name))["checks"] == []


def test_joint_bounds_keyed_by_name_are_the_list_with_the_others_unbounded():
    """The Allegro's joints by URDF name: bounding two of them is the per-joint list with the others
    free (1e9), on the compiled program and on cvxpy's."""
    spec = example("allegro-power")
    names = solver.analyse(spec)["joint_names"]
    keyed = {"joint_1.0": 0.01, "joint_12.0": 0.02}
    listed = [keyed.get(n, 1e9) for n in names]
    by_name = solver.solve(_limited(spec, joint_displacement=keyed))
    by_list = solver.solve(_limited(spec, joint_displacement=listed))
    assert by_name["status"] == by_list["status"] == "optimal"
    assert by_name["margin"] == pytest.approx(by_list["margin"], rel=1e-5)
    ref = solver.solve(_limited(spec, joint_displacement=keyed) | {"solver": "cvxpy"})
    assert by_name["margin"] == pytest.approx(ref["margin"], rel=1e-5)
    moved = dict(zip(names, by_name["joint_displacement"], strict=True))
    assert abs(moved["joint_1.0"]) <= 0.01 * (1 + 1e-6) and abs(moved["joint_12.0"]) <= 0.02 * (1 + 1e-6)
    with pytest.raises(solver.SpecError, match=r"^limits.joint_torque.thumb: no joint 'thumb'; joints: joint_0.0, "):
        solver.parse_spec(_limited(spec, joint_torque={"thumb": 1.0}))


def _soft_joints(name: str, bound: float | None) -> dict:
    spec = example(name)
    for j in spec["joints"]:
        j["stiffness"] *= 0.05
    if bound is not None:
        spec["limits"]["joint_displacement"] = bound
    return spec


def test_the_linear_model_hint_says_what_moves_beyond_a_bound_that_is_met():
    """With limits.joint_displacement set and met, "bound it" is no fix: the joint's motion goes
    beyond the threshold because its servo gives under the torques, and the message says so."""
    r = solver.solve(_soft_joints("paper-4.4", 0.1))
    assert max(abs(v) for v in r["joint_displacement"]) <= 0.1 + 1e-9  # the set-points meet the bound
    assert max(abs(v) for v in r["joint_motion"]) > 0.1  # the joints' motion does not
    assert r["message"].startswith(
        "outside the linear model: joint j1 moves 0.108 rad (small: ≤ 0.1 rad) (the set-points meet "
        "limits.joint_displacement, but the joints move further as their servos give under the torques J^T Δt: "
        "lower it, or bound limits.joint_torque or limits.normal_force). Within the model: "
    )
    unbounded = solver.solve(_soft_joints("paper-4.4", None))["message"]
    assert "(bound limits.joint_displacement; or bound limits.object_displacement)" in unbounded
    above = solver.solve(_soft_joints("paper-4.4", 0.5))["message"]
    assert "(lower limits.joint_displacement to the threshold; or bound limits.object_displacement)" in above
