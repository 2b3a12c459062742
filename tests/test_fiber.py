"""Joint commands over the fiber (docs/method.md, the joint displacements): against a cvxpy
formulation with Δq and Δu both free (tests/references.py), on random grasps with redundant and
non-redundant limbs and every objective, and the least Δq within the bounds."""

from __future__ import annotations

import copy
from typing import Any

import cvxpy as cp
import numpy as np
import pytest
from graspopt import solver
from graspopt.solver.model.examples import example
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.references import grasp, load_motion, reference_over_every_dq, solved
from tests.strategies import redundant_specs, solve_specs


def _base_forces(spec: dict[str, Any]) -> tuple[Any, Any, Any, np.ndarray]:
    """``(s, m, d, t_base)``: the forces with no joint moved from the current state."""
    s, m, d = grasp(spec)
    t = d.load_part(s.wrench())
    if s.current_forces is not None:
        current = np.asarray(s.current_forces)
        t = t + d.P @ d.preload_coordinates(current) + d.E @ d.active_coordinates(current)
    return s, m, d, t


def _forward_map(m) -> np.ndarray:
    K, G, J = m.K, m.G, m.J
    return K @ (J - G.T @ np.linalg.pinv(G @ K @ G.T) @ G @ K @ J)


def _exact(spec: dict[str, Any]) -> dict[str, Any]:
    spec = copy.deepcopy(spec)
    spec.pop("friction_model", None)
    return spec


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.one_of(solve_specs(max_contacts=4), redundant_specs()))
def test_unbounded_dq_produces_the_forces_and_is_the_least_norm_one(spec):
    spec = _exact(spec)
    r = solver.solve(spec)
    assume(r["status"] == "optimal" and r["joint_displacement"])
    s, m, d, t_base = _base_forces(spec)
    # the active change from y (the reported t is rounded to 1e-7 of its largest force)
    dq, change = np.array(r["joint_displacement"]), d.E @ (np.array(r["y"]) - np.array(r["y0"]))
    scale = max(1.0, float(np.abs(r["t"]).max()))
    M = _forward_map(m)
    np.testing.assert_allclose(M @ dq, change, rtol=0, atol=1e-9 * scale * max(1.0, float(np.abs(M).max())))
    least = np.linalg.pinv(M / m.unit_scale[:, None], rcond=1e-10) @ (change / m.unit_scale)
    assert np.linalg.norm(dq) == pytest.approx(np.linalg.norm(least), rel=1e-9, abs=1e-12 * scale)


def _bounded(spec: dict[str, Any], draw: st.DrawFn) -> dict[str, Any]:
    """Some joints bounded to a fifth of their unbounded motion, the others to ten times it, and
    sometimes the object's rotation to half of it: where the joints are redundant the best answer
    moves along the fiber to meet them (the wrist turning the object back, say)."""
    free = solver.solve(spec)
    assume(free["status"] == "optimal" and free["joint_displacement"])
    # a command a robot could take (hypothesis likes fingers at one point, turning 1e4 rad), on a
    # grasp whose rank is not a matter of the tolerance (M's singular values clear of 1e-9)
    assume(max(abs(x) for x in free["joint_displacement"]) < 2.0)
    _, m, _ = grasp(spec)
    sv = np.linalg.svd(_forward_map(m) / m.unit_scale[:, None], compute_uv=False)
    assume(not np.any((sv > 1e-12 * sv[0]) & (sv < 1e-6 * sv[0])))
    tight = [draw(st.booleans()) for _ in free["joint_displacement"]]
    bound = [max((0.2 if t else 10.0) * abs(x), 1e-3) for x, t in zip(free["joint_displacement"], tight, strict=True)]
    spec = spec | {"limits": spec.get("limits", {}) | {"joint_displacement": bound}}
    turned = float(np.abs(free["object_displacement"][3:]).max())
    if draw(st.booleans()) and turned > 1e-4:  # the object turns half as far: the hand can turn it back
        spec["limits"]["object_displacement"] = {"rotation": 0.5 * turned}
    return spec


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.one_of(solve_specs(max_contacts=4), redundant_specs()), st.data())
def test_bounded_the_optimum_is_the_best_over_every_dq_within_the_bounds(spec, data):
    spec = _bounded(_exact(spec), data.draw)
    s, m, d = grasp(spec)
    assume(d.unresisted.shape[1] == 0)  # an object free to move makes its bound meaningless
    r = solver.solve(spec)
    status, value, _ = reference_over_every_dq(spec)
    if status != cp.OPTIMAL or r["status"] != "optimal":
        assert not (status == cp.INFEASIBLE and r["status"] == "optimal"), r["message"]
        return
    got = r["objective"]["value"]
    # to the solvers' accuracy on the forces: each meets the bounds to its feasibility tolerance on
    # its own program's scale (seen: -14.199888 N here against cvxpy's -14.200105, with a joint
    # 1.2e-7 rad past its 1e-3 rad bound; -107.303756 against -107.303628 N, almost solved)
    scale = max(1.0, float(np.abs(r["t"]).max()))
    assert got == pytest.approx(value, rel=1e-5, abs=2e-5 * scale), r["message"]
    bound = np.resize(np.asarray(spec["limits"]["joint_displacement"]), len(r["joint_displacement"]))
    assert np.all(np.abs(r["joint_displacement"]) <= bound * (1 + 1e-5) + 1e-6)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(redundant_specs(), st.data())
def test_bounded_dq_is_the_least_that_gives_the_optimal_forces(spec, data):
    spec = _bounded(_exact(spec) | {"objective": {"kind": "max_margin"}}, data.draw)
    r = solver.solve(spec)
    assume(r["status"] == "optimal")
    s, m, d, t_base = _base_forces(spec)
    assume(d.unresisted.shape[1] == 0)
    q = m.J.shape[1]
    dq, du = cp.Variable(q), cp.Variable(6)
    target = d.E @ (np.array(r["y"]) - np.array(r["y0"]))  # not the reported t: that is rounded
    cons = [m.K @ (m.J @ dq - m.G.T @ du) == target]
    bound = np.resize(np.asarray(spec["limits"]["joint_displacement"]), q)
    cons += [dq <= bound, dq >= -bound]
    rotation = (spec["limits"].get("object_displacement") or {}).get("rotation")
    if rotation is not None:  # on the object's whole displacement, the load change's part included
        whole = du + load_motion(s, m)
        cons += [whole[3:] <= rotation, whole[3:] >= -rotation]
    prob = cp.Problem(cp.Minimize(cp.sum_squares(dq)), cons)
    assume(solved(prob) == cp.OPTIMAL)  # the read t is rounded: equality may be out of reach
    mine = np.linalg.norm(r["joint_displacement"])
    assert mine == pytest.approx(np.sqrt(max(prob.value, 0.0)), rel=1e-6, abs=1e-7 * max(1.0, float(bound.max())))


def test_a_bound_on_the_object_is_met_by_the_hand_carrying_it_back():
    """4.3: turning the whole finger about joint 1 carries the object rigidly. A bound on the
    object's rotation is met by that turn, at no cost in margin."""
    spec = example("paper-4.3")
    free = solver.solve(spec)
    turned = abs(free["object_displacement"][3])
    assert turned > 0.1
    bounded = spec | {"limits": spec.get("limits", {}) | {"object_displacement": {"rotation": 0.5 * turned}}}
    r = solver.solve(bounded)
    assert r["status"] == "optimal" and r["margin"] == pytest.approx(free["margin"], rel=1e-6)
    assert abs(r["object_displacement"][3]) <= 0.5 * turned * (1 + 1e-6)
    assert abs(r["joint_displacement"][0]) > 0.0  # joint 1 turns to carry it back
    assert r["analysis"]["joint_redundancy"] == 1


# --- per-joint weights: the least ‖W Δq‖ --------------------------------------------------


def _weights(spec: dict[str, Any], draw: st.DrawFn) -> list[float]:
    return [draw(st.sampled_from([0.1, 1.0, 3.0, 30.0])) for _ in spec["joints"]]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(redundant_specs(), st.data())
def test_weighted_unbounded_dq_is_the_least_weighted_norm_one(spec, data):
    """Among the Δq with M Δq = Δt, the one of least ‖W Δq‖: W^{-1} (M W^{-1})^+ Δt."""
    spec = _exact(spec)
    w = np.array(_weights(spec, data.draw))
    r = solver.solve(spec | {"objective": spec["objective"] | {"joint_weights": w.tolist()}})
    assume(r["status"] == "optimal")
    s, m, d, _ = _base_forces(spec)
    dq, change = np.array(r["joint_displacement"]), d.E @ (np.array(r["y"]) - np.array(r["y0"]))
    scale = max(1.0, float(np.abs(r["t"]).max()))
    M = _forward_map(m)
    np.testing.assert_allclose(M @ dq, change, rtol=0, atol=1e-9 * scale * max(1.0, float(np.abs(M).max())))
    least = np.linalg.pinv((M / w) / m.unit_scale[:, None], rcond=1e-10) @ (change / m.unit_scale) / w
    assert np.linalg.norm(w * dq) == pytest.approx(np.linalg.norm(w * least), rel=1e-9, abs=1e-12 * scale)
    # and the weights do not change what the fiber is, only which of its points is returned: the
    # same program, solved by another persistent solver, to Clarabel's accuracy
    plain = solver.solve(spec)
    assert r["objective"]["value"] == pytest.approx(plain["objective"]["value"], rel=1e-6, abs=1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(redundant_specs(), st.data())
def test_weighted_bounded_dq_is_the_least_weighted_one_within_the_bounds(spec, data):
    spec = _bounded(_exact(spec) | {"objective": {"kind": "max_margin"}}, data.draw)
    w = np.array(_weights(spec, data.draw))
    r = solver.solve(spec | {"objective": {"kind": "max_margin", "joint_weights": w.tolist()}})
    assume(r["status"] == "optimal")
    s, m, d, t_base = _base_forces(spec)
    assume(d.unresisted.shape[1] == 0)
    q = m.J.shape[1]
    dq, du = cp.Variable(q), cp.Variable(6)
    target = d.E @ (np.array(r["y"]) - np.array(r["y0"]))
    bound = np.resize(np.asarray(spec["limits"]["joint_displacement"]), q)
    cons = [m.K @ (m.J @ dq - m.G.T @ du) == target, dq <= bound, dq >= -bound]
    rotation = (spec["limits"].get("object_displacement") or {}).get("rotation")
    if rotation is not None:
        whole = du + load_motion(s, m)
        cons += [whole[3:] <= rotation, whole[3:] >= -rotation]
    prob = cp.Problem(cp.Minimize(cp.sum_squares(cp.multiply(w, dq))), cons)
    assume(solved(prob) == cp.OPTIMAL)
    mine = np.linalg.norm(w * np.array(r["joint_displacement"]))
    assert mine == pytest.approx(np.sqrt(max(prob.value, 0.0)), rel=1e-6, abs=1e-7 * max(1.0, float((w * bound).max())))


def _telescoping_finger() -> dict[str, Any]:
    """A slide carrying a prismatic finger along the same axis, pressing a block against the palm
    with at least 10 N: only the sum of the two motions matters (the fiber is (1, −1)/√2)."""
    comp = {"linear": 1e-4, "angular": 0.1}
    touch = {"model": "frictionless", "compliance": comp}
    return {
        "joints": [
            {"name": "slide", "type": "prismatic", "axis": [1, 0, 0], "stiffness": 2000.0},
            {"name": "finger", "type": "prismatic", "axis": [1, 0, 0], "parent": "slide", "stiffness": 2000.0},
        ],
        "contacts": [
            {"name": "tip", "link": "finger", "position": [-0.04, 0, 0], "normal": [1, 0, 0], **touch},
            {"name": "palm", "link": None, "position": [0.04, 0, 0], "normal": [-1, 0, 0], **touch},
        ],
        "load": {"force": [0, 0, 0]},
        "objective": {"kind": "min_force", "margin": 0.0},
        "limits": {"normal_force": [10.0, None]},
    }


def test_a_heavy_weight_on_the_slide_moves_the_finger_instead():
    """Unweighted, the two joints share the motion; the slide weighted 100 moves 1/10001 of it
    (least 100² a² + b² with a + b fixed), and the fiber's basis is W-orthonormal."""
    spec = _telescoping_finger()
    plain = solver.solve(spec)
    total = sum(plain["joint_displacement"])
    assert plain["joint_displacement"] == pytest.approx([total / 2] * 2, rel=1e-9)
    heavy = solver.solve(spec | {"objective": spec["objective"] | {"joint_weights": [100.0, 1.0]}}, bases=True)
    assert heavy["objective"]["value"] == pytest.approx(plain["objective"]["value"], rel=1e-9)
    assert heavy["joint_displacement"] == pytest.approx([total / 10001, total * 10000 / 10001], rel=1e-6)
    basis, w = np.array(heavy["analysis"]["fiber"]), np.array([100.0, 1.0])
    np.testing.assert_allclose(basis.T @ (w[:, None] ** 2 * basis), np.eye(1), atol=1e-12)


def test_joint_weights_need_one_per_joint():
    with pytest.raises(solver.SpecError, match=r"objective.joint_weights: expected 3 weights \(one per joint\), got 2"):
        solver.parse_spec(example("paper-4.3") | {"objective": {"joint_weights": [1.0, 2.0]}})
    with pytest.raises(solver.SpecError, match=r"objective.joint_weights\[1\]"):
        solver.parse_spec(example("paper-4.3") | {"objective": {"joint_weights": [1.0, 0.0, 1.0]}})


@pytest.mark.parametrize("name", ["allegro-fingertip", "paper-4.3"])
def test_the_program_over_joint_coordinates_solves_to_the_definitions_y(name):
    """Where the program moves along the fiber it is solved over x' = M_q y + N z (unit rows for
    the joint boxes); read back, its (y, z) is a solution of the definition's program with the
    definition's optimum (the max-margin optimum need not be unique: its value is compared)."""
    from graspopt.solver.kinematics.grasp import grasp_of
    from graspopt.solver.optimisation.backends import clarabel_
    from graspopt.solver.optimisation.problem import load_displacement_of, parameters_of
    from graspopt.solver.optimisation.statement import statement_of
    from graspopt.solver.results.compiled import build

    from tests.reference_program import cone_program

    spec = example(name)
    if name == "paper-4.3":
        spec = spec | {"limits": spec.get("limits", {}) | {"object_displacement": {"rotation": 0.3}}}
    s = solver.parse_spec(spec)
    c = build(grasp_of(s))
    assert c.fiber is not None and c.clarabel.parametric.coordinates is not None
    d = c.decomposition
    g = grasp_of(s)
    t0, y0 = parameters_of(d, "active", g.load, g.current_forces)
    fast = c.clarabel.solve(np.concatenate([t0, y0, load_displacement_of(d, "active", g.load, g.current_forces)]))
    program = cone_program(statement_of(g, d, "active"))
    plain = clarabel_.solve_program(program)
    assert fast.status == plain.status == "optimal"
    assert fast.value == pytest.approx(plain.value, rel=1e-6)
    slack = program.b - program.A @ np.append(fast.y, fast.value)  # x = (y, z, s)
    assert clarabel_._in_cones(slack, program.cones, tol=1e-6 * max(1.0, float(np.abs(program.b).max())))
