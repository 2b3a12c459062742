"""The optimiser (docs/method.md, the optimisation): fast path against the cvxpy reference, and the result's invariants."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SolverError, decompose, grasp_matrices, parse_spec
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.model.examples import example
from graspopt.solver.optimisation.assembly import stated
from graspopt.solver.optimisation.diagnosis import diagnose
from graspopt.solver.results.margins import ROUND_OFF, grasp_margin
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import opposed_frictionless, solve_specs


def _decomposition(spec: dict):
    return decompose(grasp_matrices(parse_spec(spec)))


def _at_the_boundary(spec: dict) -> bool:
    """True when the limits are feasible only by a hair (statuses may then differ)."""
    s = parse_spec(spec)
    _, report = diagnose(stated(grasp_of(s), _decomposition(spec)))
    return all(r["violation"] < 1e-4 for r in report)


@settings(max_examples=150)
@given(solve_specs())
def test_fast_path_agrees_with_the_cvxpy_reference(spec):
    fast = solver.solve(spec)
    ref = solver.solve(spec | {"solver": "cvxpy"})
    assert fast["solver"]["backend"] == "clarabel" and ref["solver"]["backend"] == "cvxpy"
    if fast["status"] != ref["status"]:
        assert _at_the_boundary(spec), (fast["status"], ref["status"])
        return
    if fast["status"] == "optimal":
        a, b = fast["objective"]["value"], ref["objective"]["value"]
        assert a == pytest.approx(b, rel=1e-4, abs=1e-4)


@settings(max_examples=150)
@given(solve_specs(), st.lists(st.floats(-5, 5), min_size=36, max_size=36), st.booleans())
def test_result_invariants(spec, values, with_current):
    d = _decomposition(spec)
    m = d.matrices
    l = m.J.shape[0]
    current = np.resize(np.array(values), l)
    if with_current:
        spec = spec | {"current_forces": current.tolist()}
    r = solver.solve(spec)
    t = np.array(r["t"])
    w = np.array([*spec["load"]["force"], *spec["load"]["moment"]])
    scale = 1.0 + np.abs(t).max() + np.abs(w).max()
    parts = {k: np.array(v) for k, v in r["parts"].items()}
    # numbers within the stated round-off are reported as 0 (margins.ROUND_OFF, moments through L)
    size = max(np.abs(v / m.unit_scale).max(initial=0.0) for v in (t, *parts.values()))
    eps = 3 * ROUND_OFF * size + 1e-9 * scale
    # the parts add up to t, and each one is what the unique split says it is
    assert np.allclose(parts["load"] + parts["active"] + parts["preload"], t, atol=eps * max(1.0, m.length_scale))
    load, active, preload = d.split(t)
    if r["analysis"]["load_balanced"]:  # else t is a projection, and G's conditioning shows in a re-split
        assert np.allclose(parts["preload"], preload, atol=1e-6 * scale)
        assert np.allclose(parts["load"], load, atol=1e-6 * scale)
    # the preload is held: it is the given one
    expected = d.split(current)[2] if with_current else np.zeros(l)
    assert np.allclose(parts["preload"], expected, atol=1e-6 * scale)
    # equilibrium, when the load can be balanced
    if r["analysis"]["load_balanced"]:
        assert np.allclose(m.G @ t, -w, atol=1e-6 * scale)
    # eq. 11: the joint displacements and the object's active part produce the active change
    dy = np.array(r["y"]) - np.array(r["y0"])
    dq, du = np.array(r["joint_displacement"]), np.array(r["object_displacement_parts"]["active"])
    assert np.allclose(m.K @ (m.J @ dq - m.G.T @ du), d.E @ dy, atol=1e-6 * scale * max(1.0, np.abs(m.K).max()))
    # torques within round-off of the forces (ROUND_OFF of their size, through each joint's gain) read 0
    assert np.allclose(
        r["joint_torques"], m.J.T @ t, atol=1e-9 * scale + 3 * ROUND_OFF * size * m.torque_gain.max(initial=0)
    )
    # every margin recomputes from t
    for i, c in enumerate(parse_spec(spec).contacts):
        rc = r["contacts"][i]
        tb = t[m.blocks[i]]
        n = np.array(c.normal)
        f = tb[0] * n if c.model == "frictionless" else tb[:3]
        fn = f @ n
        ft = np.linalg.norm(f - fn * n)
        mn = tb[3] if c.model == "soft_finger" else (tb[3:] @ n if c.model == "complete" else 0.0)
        expected_margin = {
            "frictionless": fn,
            "hard_finger": (c.friction or 0) * fn - ft,
            "soft_finger": (c.friction or 0) * fn - np.hypot(ft, (c.friction or 0) / (c.torsional_friction or 1) * mn),
            "complete": None,
        }[c.model]
        assert rc["normal_force"] == pytest.approx(fn, abs=eps)
        if expected_margin is None or r["status"] == "unbalanced":  # an unbalanced load has no margins
            assert rc["margin"] is None
        else:
            assert rc["margin"] == pytest.approx(expected_margin, abs=eps)
    margins = [c["margin"] for c in r["contacts"] if c["margin"] is not None]
    assert r["margin"] == (min(margins) if margins else None)
    if r["status"] == "optimal" and r["objective"]["kind"] == "max_margin" and margins:
        assert r["objective"]["value"] == pytest.approx(r["margin"], abs=1e-5 * scale) or (
            parse_spec(spec).friction_model.kind == "pyramid" and r["objective"]["value"] <= r["margin"] + 1e-6 * scale
        )


@settings(max_examples=100)
@given(solve_specs())
def test_pyramid_optimum_never_exceeds_the_cone_optimum(spec):
    spec = spec | {"objective": {"kind": "max_margin"}}
    cone = solver.solve(spec | {"friction_model": {"kind": "cone"}})
    pyr = solver.solve(spec | {"friction_model": {"kind": "pyramid", "facets": 6}})
    if cone["status"] == pyr["status"] == "optimal" and cone["margin"] is not None:
        assert pyr["objective"]["value"] <= cone["objective"]["value"] + 1e-6 * (1 + abs(cone["objective"]["value"]))
        # the margin of the pyramid's forces, measured on the true cones, is no better either
        assert pyr["margin"] <= cone["margin"] + 1e-6 * (1 + abs(cone["margin"]))


# --- the paper's point --------------------------------------------------------


def test_the_gripper_cannot_hold_what_an_all_internal_forces_optimiser_promises():
    spec = example("paper-4.1")
    active = solver.solve(spec)
    internal = solver.solve(spec, subspace="internal")
    assert active["status"] == internal["status"] == "optimal"
    assert not active["holds"] and active["margin"] < 0
    assert active["slips_first"] is not None
    assert internal["holds"] and internal["margin"] > 0
    # with the preload of that promised grasp in the hand, the joint can finish the job
    held = solver.solve(spec | {"current_forces": internal["t"]})
    assert held["holds"]
    assert held["margin"] >= internal["margin"] - 1e-6


@pytest.mark.parametrize(
    ("name", "holds"), [("paper-4.1", False), ("paper-4.2", False), ("paper-4.3", True), ("paper-4.4", True)]
)
def test_paper_examples_under_their_own_weight(name, holds):
    r = solver.solve(example(name))
    assert r["status"] == "optimal"
    assert r["holds"] is holds
    assert r["analysis"]["e"] == len(r["y"])


# --- infeasibility is explained -----------------------------------------------


def test_a_contact_that_would_have_to_pull_is_named():
    # a load along +y stretches the spring at a (y < 0): with no joints the squeeze
    # is preload (zero), so a would have to pull half the load
    r = solver.solve(opposed_frictionless([0, 5.0, 0]))
    assert r["status"] == "infeasible" and not r["holds"]
    (entry,) = r["infeasibility"]
    assert entry["kind"] == "normal_force_min" and entry["contact"] == "a"
    assert entry["violation"] == pytest.approx(2.5, rel=1e-4)
    assert entry["message"] == "contact a would have to pull with 2.5 N"
    assert "contact a would have to pull with 2.5 N" in r["message"]


def test_a_force_limit_that_blocks_is_named_with_the_amount():
    # the gripper's load sharing alone needs ~7 N at c1: a 2 N cap cannot hold
    spec = example("paper-4.1") | {"limits": {"normal_force": [0.0, 2.0]}}
    r = solver.solve(spec)
    assert r["status"] == "infeasible" and not r["holds"]
    kinds = {(e["kind"], e["contact"]) for e in r["infeasibility"]}
    assert ("normal_force_max", "c3") in kinds
    # the reported best grasp respects the limits widened by exactly the reported amounts
    total = sum(e["violation"] for e in r["infeasibility"])
    over = sum(max(c["normal_force"] - 2.0, 0.0) + max(-c["normal_force"], 0.0) for c in r["contacts"])
    assert over == pytest.approx(total, rel=1e-4, abs=1e-5)


def test_a_torque_bound_that_blocks_names_the_joint():
    spec = example("paper-4.4") | {"limits": {"normal_force": [1.0, 100.0], "joint_torque": 1e-4}}
    r = solver.solve(spec)
    assert r["status"] == "infeasible"
    assert any(e["kind"].startswith("joint_torque") and e["joint"] in ("j1", "j2", "j3") for e in r["infeasibility"])


def test_a_required_margin_that_cannot_be_met_says_the_best_reachable():
    spec = example("paper-4.1") | {"objective": {"kind": "min_force", "margin": 1.0}}
    r = solver.solve(spec)
    assert r["status"] == "infeasible"
    (entry,) = r["infeasibility"]
    assert entry["kind"] == "margin"
    best = solver.solve(example("paper-4.1"))["margin"]
    assert entry["violation"] == pytest.approx(1.0 - best, rel=1e-4)


def test_an_unbalanced_load_is_reported_not_projected_away():
    spec = opposed_frictionless([0, 0, -9.81])
    r = solver.solve(spec)
    assert r["status"] == "unbalanced" and not r["holds"]
    assert r["infeasibility"][0]["kind"] == "equilibrium"
    assert r["analysis"]["unbalanced_load"] == pytest.approx([0, 0, -9.81, 0, 0, 0])
    # nothing in it looks like a held grasp
    assert r["margin"] is None and r["objective"]["value"] is None and r["weakest_contact"] is None
    assert all(c["margin"] is None for c in r["contacts"])
    assert r["message"].startswith(
        "the load cannot be balanced: its force along z, -9.81 N, has no contact to resist it"
    )


def test_an_unbounded_margin_is_a_grasp_that_holds_with_advice():
    spec = example("paper-4.4") | {"limits": {"normal_force": [0.0, None]}}
    r = solver.solve(spec)
    assert r["status"] == "unbounded" and r["holds"]
    assert r["validity"]["linear_model_ok"]  # the least squeeze moves the joints little
    assert r["message"] == (
        "the grasp holds: its margin grows without bound as the hand squeezes harder (nothing caps the normal "
        "forces). Shown: the least squeeze that holds it, Σ f_n = 13.58 N with every margin ≥ 0 N; bound "
        "limits.normal_force from above for the largest margin within a cap"
    )


# --- objectives ---------------------------------------------------------------


def test_min_force_meets_its_margin_with_less_force_than_max_margin():
    base = example("paper-4.4")
    robust = solver.solve(base)
    light = solver.solve(base | {"objective": {"kind": "min_force", "margin": 1.0}})
    assert light["status"] == "optimal"
    assert light["margin"] == pytest.approx(1.0, abs=1e-5)
    assert sum(c["normal_force"] for c in light["contacts"]) < sum(c["normal_force"] for c in robust["contacts"])
    assert light["objective"]["value"] == pytest.approx(sum(c["normal_force"] for c in light["contacts"]), rel=1e-6)


def test_min_change_keeps_a_grasp_that_already_holds():
    base = example("paper-4.4")
    held = solver.solve(base)  # strictly inside the wider limits below
    wider = {"normal_force": [0.0, 150.0]}
    r = solver.solve(base | {"objective": {"kind": "min_change"}, "current_forces": held["t"], "limits": wider})
    assert r["status"] == "optimal" and r["holds"]
    assert np.allclose(r["y"], r["y0"], atol=1e-6)
    assert np.allclose(r["joint_displacement"], 0.0, atol=1e-6)


def test_min_effort_needs_no_more_torque_than_max_margin():
    base = example("paper-4.4")
    effort = solver.solve(base | {"objective": {"kind": "min_effort"}})
    robust = solver.solve(base)
    assert effort["status"] == "optimal" and effort["holds"]
    assert np.linalg.norm(effort["joint_torques"]) <= np.linalg.norm(robust["joint_torques"]) + 1e-9
    assert effort["objective"]["value"] == pytest.approx(np.sum(np.square(effort["joint_torques"])), rel=1e-5, abs=1e-9)


# --- backends -----------------------------------------------------------------


@pytest.mark.parametrize("backend", ["osqp", "highs", "scs", "qpsolvers-clarabel", "cvxpy"])
def test_pyramid_backends_agree(backend):
    spec = example("paper-4.4") | {"friction_model": {"kind": "pyramid", "facets": 8}}
    ref = solver.solve(spec)
    r = solver.solve(spec | {"solver": backend})
    assert r["status"] == "optimal"
    # an inaccurate first-order answer is re-solved, never returned as if exact
    assert r["objective"]["value"] == pytest.approx(ref["objective"]["value"], rel=1e-5, abs=1e-5)


@settings(max_examples=40)
@given(solve_specs(), st.sampled_from(["osqp", "highs", "scs"]))
def test_every_linear_backend_keeps_its_word_on_random_grasps(spec, backend):
    spec = spec | {"friction_model": {"kind": "pyramid", "facets": 8}}
    ref, r = solver.solve(spec), solver.solve(spec | {"solver": backend})
    if ref["status"] == r["status"] == "optimal":
        scale = 1.0 + abs(ref["objective"]["value"])
        assert abs(r["objective"]["value"] - ref["objective"]["value"]) <= 1e-4 * scale, r["solver"]


def test_a_linear_backend_refuses_the_exact_cones_clearly():
    with pytest.raises(SolverError, match="solver 'osqp' takes linear constraints only: use friction_model"):
        solver.solve(example("paper-4.4") | {"solver": "osqp"})


def test_the_persistent_solver_matches_a_fresh_one_when_the_load_changes():
    from graspopt.solver import cache
    from graspopt.solver.optimisation.backends.clarabel_ import solve as fresh

    cache.shared.clear()  # the first call sets the persistent solver up, the others update it
    base = example("paper-4.4")
    for fz in (-9.81, -20.0, -3.0, 5.0):
        spec = copy.deepcopy(base)
        spec["load"]["force"] = [1.0, 0.5, fz]
        r = solver.solve(spec)
        s = parse_spec(spec)
        ref = fresh(stated(grasp_of(s), _decomposition(spec)))
        assert r["objective"]["value"] == pytest.approx(ref.value, rel=1e-6, abs=1e-8)
        assert np.allclose(r["y"], ref.y, atol=1e-5)


def test_a_solve_that_runs_out_of_iterations_is_tried_again_unscaled():
    """Every contact bonded, no load, torque bounds that y = 0 meets strictly: with Clarabel's
    equilibration this ran out of iterations (a hypothesis case of the quality tests); once more
    without it, it solves."""
    bonded = {"model": "complete", "normal": [-1.0, -1.0, -1.0], "compliance": {"linear": 1e-05, "angular": 0.05}}
    spec = {
        "reference_point": [-0.02, -0.02, -0.02],
        "joints": [
            {"name": "j0", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.0458], "stiffness": 1.0},
            {"name": "j1", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "stiffness": 1.0},
            {"name": "j2", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "stiffness": 1.0},
        ],
        "contacts": [
            bonded | {"name": "c0", "link": "j0", "position": [-0.05, -0.05, -0.05]},
            bonded | {"name": "c1", "link": None, "position": [-0.05, -0.05, -0.05]},
            bonded | {"name": "extra", "link": None, "position": [0.0, 0.0, 0.0], "normal": [-1.0, 0.5, 0.25]},
        ],
        "load": {"force": [0.0, 0.0, 0.0]},
        "limits": {"normal_force": [0.0, 100.0], "joint_torque": 5.0},
    }
    r = solver.solve(spec, subspace="internal")
    assert r["status"] == "optimal" and r["holds"], r["message"]
    assert r["solver"]["status"] == "Solved"


@settings(max_examples=80, deadline=None)
@given(solve_specs(), st.sampled_from(["active", "internal"]), st.sampled_from([1.0, 1e-6]))
def test_the_readout_equals_the_quantities_computed_one_by_one(spec, subspace, step):
    """The read-out's stacked maps against the per-quantity definitions: contact_forces on the reported t,
    J^T t, and displacements() (each with the round-off rule of its docstring)."""
    from graspopt.solver.optimisation.problem import load_displacement_of, parameters_of
    from graspopt.solver.results.compiled import build

    from tests.reference_readout import contact_forces, displacements

    s = parse_spec(spec)
    c = build(grasp_of(s), subspace)
    d, m = c.decomposition, c.decomposition.matrices
    w = s.wrench()
    forces = np.linspace(-5.0, 5.0, s.l).tolist()  # current forces: y0 away from 0, as a measured grasp has it
    t0, y0 = parameters_of(d, subspace, w, forces)
    u = load_displacement_of(d, subspace, w, forces)
    basis = d.E if subspace == "active" else d.A
    # any point will do; a small step puts displacements near their round-off cut
    y = y0 + step * np.linspace(-1.0, 1.0, len(y0)) * (1.0 + np.abs(y0).max(initial=0.0))
    r = c.readout.read(y, y0, t0, w, u)
    t = np.array(r.t)
    scale = 1.0 + np.abs(t / m.unit_scale).max(initial=0.0)
    # the read-out's round-off rule: within ROUND_OFF of the largest, per unit (N, and N·m through L)
    assert np.allclose(t, t0 + basis @ y, atol=2 * ROUND_OFF * scale * m.unit_scale + 1e-12 * scale)
    sizes = [np.abs(np.array(v) / m.unit_scale).max(initial=0.0) for v in (r.t, r.load, r.active, r.preload)]
    eps = ROUND_OFF * max(sizes)
    ref = contact_forces(m, t, eps)
    assert [c["name"] for c in r.contacts] == [c.name for c in s.contacts]
    for key, want in [
        ("force", ref.force),
        ("moment", ref.moment),
        ("normal_force", ref.normal_force),
        ("tangential_force", ref.tangential_force),
        ("normal_moment", ref.normal_moment),
    ]:
        got = np.array([c[key] for c in r.contacts])
        assert np.allclose(got, want, rtol=1e-12, atol=2 * eps * scale), key
    margins = np.array([np.nan if c["margin"] is None else c["margin"] for c in r.contacts])
    assert np.allclose(margins, ref.margin, rtol=1e-12, atol=2 * eps * scale, equal_nan=True)
    assert np.array_equal(np.isnan(margins), m.bonded)
    assert np.allclose(r.torques, m.J.T @ t, atol=2 * eps * m.torque_gain.max(initial=0.0) + 1e-12)
    # the reader's own table of t and its Δq alone are the solve's, number for number (the one path
    # of design's preload table and evaluate's Δq); the table's cut is t's own, at most the solve's
    alone = c.readout.reader.contacts(t)
    for got, want in zip(alone, r.contacts, strict=True):
        assert got["force"] == want["force"] and got["moment"] == want["moment"]
        for key in ("normal_force", "tangential_force", "normal_moment", "margin"):
            assert got[key] == want[key] or abs(got[key] - want[key]) <= eps * max(1.0, m.length_scale), key
    assert c.readout.reader.joint_displacement(y, y0) == r.joint_displacement
    # a control loop's read-out is the same numbers, bit for bit
    t_, dq_, margin_ = c.readout.read_arrays(y, y0, t0, w, u)
    assert t_.tolist() == r.t and margin_ == r.margin
    assert (None if dq_ is None else dq_.tolist()) == r.joint_displacement
    if subspace == "active":
        # the read-out forms M y − M y0, displacements() M (y − y0): equal within the rule's own cut
        dq, du = displacements(d, y, y0)
        cut = ROUND_OFF * np.abs(np.concatenate([y, y0])).max(initial=0.0) * d.displacement_map[1]
        assert np.allclose(r.joint_displacement, dq, rtol=1e-12, atol=0.0) or np.all(
            np.abs(np.array(r.joint_displacement) - dq) <= cut[:-6]
        )
        assert np.all(np.abs(np.array(r.object_active) - du) <= np.maximum(cut[-6:], 1e-12 * np.abs(du)))
        # the load's part is u, the whole the sum of the two (each within its round-off cut)
        units = np.array([1.0, 1.0, 1.0, m.length_scale, m.length_scale, m.length_scale])
        u_cut = ROUND_OFF * np.abs(u * units).max() / units
        assert np.all(np.abs(np.array(r.object_load) - u) <= u_cut)
        total = np.array(r.object_load) + np.array(r.object_active)
        assert np.all(np.abs(np.array(r.object_displacement) - total) <= 2 * (cut[-6:] + u_cut) + 1e-12 * np.abs(total))
        # the joints' motion from its definition: the set-points less the servos' wind-up C_q J^T (t − t_c)
        servo = np.array([1.0 / j.stiffness for j in s.joints]) if s.stiffness_matrix is None else None
        if servo is None:
            assert r.joint_motion is None
        else:
            wound = servo * (m.J.T @ (t - np.array(forces)))
            gain = (
                np.abs(r.joint_motion).max(initial=0.0) + np.abs(wound).max(initial=0.0) + np.abs(dq).max(initial=0.0)
            )
            # the motion is read from the set-points before their round-off cut: within it of the reported ones
            assert np.allclose(
                r.joint_motion, np.array(r.joint_displacement) - wound, rtol=1e-7, atol=1e-6 * gain + cut[:-6]
            )
        moved = r.joint_displacement if servo is None else r.joint_motion
        assert r.largest == _largest_displacements(moved, r.object_displacement, m.prismatic)
    else:
        assert r.joint_displacement is None and r.object_displacement is None and r.largest is None
        assert r.joint_motion is None and r.object_load is None
    margins = [c["margin"] for c in r.contacts]
    assert (r.margin, r.weakest) == grasp_margin([c.name for c in s.contacts], margins)


def _largest_displacements(dq: list[float], du: list[float], prismatic: np.ndarray) -> tuple:
    """The validity block's extremes as docs/results.md defines them: the largest magnitude of
    each kind and where it is, the first of equals (0.0 and -1 for none)."""

    def largest(values: list[float], where: list[int]) -> tuple[float, int]:
        sizes = [abs(v) for v in values]
        return (max(sizes), where[sizes.index(max(sizes))]) if sizes else (0.0, -1)

    kinds = prismatic.tolist()
    revolute = [i for i, p in enumerate(kinds) if not p]
    linear = [i for i, p in enumerate(kinds) if p]
    return (
        *largest([dq[i] for i in revolute], revolute),
        *largest([dq[i] for i in linear], linear),
        *largest(du[3:], [0, 1, 2]),
        *largest(du[:3], [0, 1, 2]),
    )


@settings(max_examples=80)
@given(st.integers(0, 9), st.integers(0, 9), st.floats(0.0, 1.0), st.integers(0, 2**31 - 1))
def test_the_csc_clarabel_reads_is_scipys(rows, cols, density, seed):
    """The light CSC handed to Clarabel holds what scipy's converter makes of the same dense
    matrix: the same entries, rows and column starts (exact zeros dropped), canonical."""
    from graspopt.solver.optimisation.backends.clarabel_ import Csc, csc
    from scipy import sparse

    rng = np.random.default_rng(seed)
    m = np.where(rng.random((rows, cols)) < density, rng.normal(size=(rows, cols)), 0.0)
    got, want = csc(m), sparse.csc_matrix(m)
    want.sort_indices()
    assert got.shape == want.shape and got.nnz == want.nnz and got.has_canonical_format
    assert np.array_equal(got.data, want.data) and np.array_equal(got.indices, want.indices)
    assert np.array_equal(got.indptr, want.indptr)
    by_columns = csc(np.asfortranarray(m))  # a program's A made by products may be stored so
    assert np.array_equal(by_columns.data, got.data) and np.array_equal(by_columns.indices, got.indices)
    empty = Csc.zeros(rows, cols)
    assert empty.nnz == 0 and np.array_equal(empty.indptr, np.zeros(cols + 1))


def test_every_internal_coordinate_counts_in_min_change_on_every_backend():
    """Over every internal force, min_change is ‖y − y0‖² over all h coordinates, stated afresh
    (cvxpy) as in the compiled program (clarabel)."""
    spec = example("paper-4.4") | {"objective": {"kind": "min_change", "margin": 0.5}}
    fast = solver.solve(spec, subspace="internal")
    slow = solver.solve(spec | {"solver": "cvxpy"}, subspace="internal")
    assert slow["objective"]["value"] == pytest.approx(fast["objective"]["value"], rel=1e-6)


def test_a_program_clarabel_stalls_on_is_solved_by_a_retry():
    """Found by hypothesis (test_quality): min_effort over every internal force of a grasp with two
    bonded contacts at one point. Clarabel's defaults stalled (InsufficientProgress) with and without
    equilibration; the retry with its static regularisation at 1e-7 solves it, and cvxpy agrees."""
    spec = json.loads(
        '{"name": "random", "reference_point": [-0.02, -0.02, -0.02], "joints": [{"name": "j0", "type": "revolute", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "parent": null, "stiffness": 1.0}, {"name": "j1", "type": "prismatic", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "parent": null, "stiffness": 1000.0}], "contacts": [{"name": "c0", "link": null, "position": [-0.05, -0.05, -0.022600000000000002], "normal": [-0.956, 0.9239999999999999, -0.764], "model": "complete", "friction": 0.2, "torsional_friction": 0.001, "compliance": {"linear": 1e-05, "angular": 0.05}}, {"name": "c1", "link": null, "position": [-0.05, -0.05, -0.05], "normal": [0.43399999999999994, -0.8220000000000001, -0.998], "model": "frictionless", "friction": 0.2, "torsional_friction": 0.001, "compliance": {"linear": 1e-05, "angular": 0.05}}, {"name": "c2", "link": null, "position": [-0.05, -0.05, -0.05], "normal": [-1.0, -1.0, -1.0], "model": "complete", "friction": 0.2, "torsional_friction": 0.001, "compliance": {"linear": 1e-05, "angular": 0.05}}, {"name": "c3", "link": "j1", "position": [-0.05, -0.05, -0.05], "normal": [-0.894, 0.5920000000000001, -1.0], "model": "frictionless", "friction": 0.2, "torsional_friction": 0.001, "compliance": {"linear": 1e-05, "angular": 0.05}}], "load": {"force": [-10.0, -10.0, -10.0], "moment": [-0.1, -0.1, -0.1]}, "limits": {"normal_force": [0.0, 100.0], "joint_torque": null}, "objective": {"kind": "min_effort", "margin": 0.0}}'
    )
    r = solver.solve(spec, subspace="internal")
    assert r["status"] == "optimal" and r["holds"], r["message"]
    ref = solver.solve(spec | {"solver": "cvxpy"}, subspace="internal")
    assert r["objective"]["value"] == pytest.approx(ref["objective"]["value"], abs=1e-6)


def test_a_feasible_program_clarabel_stalls_on_even_with_retries_is_answered():
    """Found by hypothesis (test_quality), the same family as above: min_effort over every internal
    force of bonded contacts, whose optimal set is a whole subspace. Clarabel stalled with every retry;
    the grasp is feasible (the diagnosis widens nothing): the active-set method answers its program
    (all nonnegative cones), where cvxpy's own form of it answered before there was one."""
    spec = json.loads(
        '{"name": "random", "reference_point": [-0.02, -0.02, -0.02], "joints": [{"name": "j0", "type": "revolute", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "parent": null, "stiffness": 1.0}, {"name": "j1", "type": "prismatic", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "parent": null, "stiffness": 1000.0}], "contacts": [{"name": "c0", "link": null, "position": [-0.05, 0.026800000000000004, -0.042800000000000005], "normal": [-0.99, 0.966, 0.246], "model": "complete", "friction": 0.2132989884416735, "torsional_friction": 0.0010471285480508996, "compliance": {"linear": 1e-05, "angular": 0.053575965261880326}}, {"name": "c1", "link": "j0", "position": [-0.0499, -0.05, -0.05], "normal": [0.556, -0.874, -0.79], "model": "frictionless", "friction": 0.2, "torsional_friction": 0.0029512092266663855, "compliance": {"linear": 1.0964781961431852e-05, "angular": 0.05482390980715926}}, {"name": "c2", "link": null, "position": [-0.05, -0.05, -0.05], "normal": [-1.0, -1.0, -1.0], "model": "complete", "friction": 0.2, "torsional_friction": 0.001, "compliance": {"linear": 1e-05, "angular": 0.07744083094562408}}, {"name": "c3", "link": "j1", "position": [0.0314, -0.0488, -0.05], "normal": [-0.996, -1.0, -0.8280000000000001], "model": "frictionless", "friction": 0.2, "torsional_friction": 0.0012589254117941673, "compliance": {"linear": 1.3182567385564071e-05, "angular": 0.05}}], "load": {"force": [-10.0, -10.0, -10.0], "moment": [-0.1, -0.1, -0.1]}, "limits": {"normal_force": [0.0, 100.0], "joint_torque": null}, "objective": {"kind": "min_effort", "margin": 0.0}}'
    )
    r = solver.solve(spec, subspace="internal")
    assert r["status"] == "optimal" and r["holds"], r["message"]
    assert r["solver"]["backend"] in ("clarabel", "cvxpy")


def test_the_spec_names_every_backend_there_is_and_no_other():
    """The spec's list (the model layer, below the optimiser) and the backends' registry agree."""
    from graspopt.solver.model.schema import KNOWN_SOLVERS
    from graspopt.solver.optimisation.backends import NAMES

    assert KNOWN_SOLVERS == NAMES


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 8), st.integers(1, 12), st.integers(0, 2**31 - 1), st.booleans())
def test_the_active_set_answer_meets_the_kkt_conditions_of_clarabels_form(n, m, seed, singular):
    """clarabel_.active_set, the last resort for a QP Clarabel left unanswered, against the
    optimality conditions of min 1/2 x'Px + q'x, A x + s = b, s >= 0 in Clarabel's signs, and
    against Clarabel's own optimum where Clarabel solves it."""
    import clarabel
    from graspopt.solver.optimisation.backends.clarabel_ import active_set
    from graspopt.solver.optimisation.backends.clarabel_ import settings as clarabel_settings
    from scipy import sparse

    rng = np.random.default_rng(seed)
    R = rng.normal(size=(1 if singular else n, n))
    P = R.T @ R + (0.0 if singular else 1e-3) * np.eye(n)  # singular: rank 1, as min_effort's
    A = np.vstack([rng.normal(size=(m, n)), np.eye(n), -np.eye(n)])  # a box keeps it bounded
    b = np.concatenate([rng.uniform(0.1, 1.0, m), np.full(2 * n, 5.0)])  # x = 0 is feasible
    q = rng.normal(size=n)
    got = active_set(sparse.csc_matrix(np.triu(P)), q, sparse.csc_matrix(A), b)
    assert got is not None and got.status == "ActiveSetSolved"
    x, z, s = got.x, got.z, got.s
    scale = 1.0 + np.abs(q).max() + np.abs(P).max() * 5.0
    assert np.all(s >= -1e-9) and np.allclose(s, b - A @ x, atol=1e-12)
    assert np.all(z >= 0.0)
    assert np.allclose(P @ x + q + A.T @ z, 0.0, atol=1e-7 * scale)  # stationarity
    assert abs(z @ s) <= 1e-7 * scale  # complementarity
    assert got.obj_val == pytest.approx(0.5 * x @ P @ x + q @ x, abs=1e-12 * scale)
    ref = clarabel.DefaultSolver(
        sparse.csc_matrix(np.triu(P)),
        q,
        sparse.csc_matrix(A),
        b,
        [clarabel.NonnegativeConeT(len(b))],
        clarabel_settings(False),
    ).solve()
    if str(ref.status).endswith("Solved"):
        assert got.obj_val == pytest.approx(ref.obj_val, rel=1e-6, abs=1e-7 * scale)


def test_a_program_without_an_interior_is_answered():
    """A hypothesis case (tests/cases/no-interior-internal.json: two frictionless normals flipped):
    min_effort over every internal force, whose best margin is 0. Clarabel and its retries
    stalled on it; the grasp holds with margin 0, as OSQP, HiGHS and SCS find."""
    from pathlib import Path

    case = json.loads((Path(__file__).parent / "cases" / "no-interior-internal.json").read_text())
    r = solver.solve(case, subspace="internal")
    assert r["status"] == "optimal"
    assert r["margin"] == pytest.approx(0.0, abs=1e-7)
    cross = solver.solve(case | {"solver": "highs"}, subspace="internal")
    assert cross["status"] == "optimal" and cross["margin"] == pytest.approx(r["margin"], abs=1e-6)


@pytest.mark.parametrize(
    "case", ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4", "paper-4.1-preloaded", 3, 5, 8, 13]
)
def test_the_benchmarks_straightforward_pipeline_finds_the_same_margin(case):
    """The bench's ``pipeline`` (G, J, K, the SVD decomposition and the program, written from the
    definitions with none of graspopt) is an independent formulation: its margin is solve's."""
    from graspopt.bench import pipeline
    from graspopt.bench.grasps import random_grasp

    spec = example(case) if isinstance(case, str) else random_grasp(case, seed=case)
    assert pipeline.covered(spec)
    want = solver.solve(spec)["objective"]["value"]
    assert pipeline.margin(spec) == pytest.approx(want, rel=1e-6, abs=1e-6)


def test_the_benchmarks_pipeline_states_only_what_it_covers():
    from graspopt.bench import pipeline

    for name in ("allegro-power", "paper-4.4-small-motion", "mujoco-three-finger-box"):
        assert not pipeline.covered(example(name)) and pipeline.margin(example(name)) is None, name


def uncapped_pinch(weight: float = 2.9, mu: float = 0.5) -> dict:
    """Two prismatic jaws squeezing a cylinder along x, its weight along −z, nothing capping the forces."""
    jaw = {"type": "prismatic", "stiffness": 1000.0}
    return {
        "name": "pinch",
        "joints": [jaw | {"name": "L", "axis": [1, 0, 0]}, jaw | {"name": "R", "axis": [-1, 0, 0]}],
        "contacts": [
            {
                "name": "L",
                "link": "L",
                "position": [-0.02, 0, 0],
                "normal": [1, 0, 0],
                "friction": mu,
                "compliance": {"linear": 1e-4},
            },
            {
                "name": "R",
                "link": "R",
                "position": [0.02, 0, 0],
                "normal": [-1, 0, 0],
                "friction": mu,
                "compliance": {"linear": 1e-4},
            },
        ],  # fmt: skip
        "load": {"force": [0, 0, -weight]},
        "objective": {"kind": "max_margin"},
    }


def test_an_uncapped_pinch_holds_and_shows_its_least_squeeze():
    """max_margin with no force cap: squeezing harder always adds margin, so the margin is
    unbounded and the grasp holds; the forces shown are the least squeeze, W/(2μ) a jaw."""
    r = solver.solve(uncapped_pinch(2.9, 0.5))
    assert r["status"] == "unbounded" and r["holds"] is True
    assert [c["normal_force"] for c in r["contacts"]] == pytest.approx([2.9, 2.9], rel=1e-6)
    assert r["margin"] == pytest.approx(0.0, abs=1e-6)
    assert r["objective"] == {"kind": "max_margin", "value": None}
    assert r["message"].startswith("the grasp holds: its margin grows without bound as the hand squeezes harder")
    assert "Σ f_n = 5.8 N with every margin ≥ 0 N" in r["message"]
    # a required margin is kept by the forces shown: μ f_n − |f_t| ≥ 1 N a jaw
    r = solver.solve(uncapped_pinch(2.9, 0.5) | {"objective": {"kind": "max_margin", "margin": 1.0}})
    assert r["holds"] and r["margin"] == pytest.approx(1.0, abs=1e-6)
    assert [c["normal_force"] for c in r["contacts"]] == pytest.approx([2.9 + 2.0, 2.9 + 2.0], rel=1e-6)


def test_the_compiled_handle_answers_an_uncapped_pinch_as_solve_does():
    """The handle's solve and solve_arrays, at another load, give the least squeeze of that load."""
    handle = solver.compile(uncapped_pinch(2.9, 0.5))
    heavier = [0, 0, -4.0, 0, 0, 0]
    r, a = handle.solve(load=heavier), handle.solve_arrays(load=heavier)
    assert r["status"] == a.status == "unbounded" and r["holds"] and a.holds
    assert [c["normal_force"] for c in r["contacts"]] == pytest.approx([4.0, 4.0], rel=1e-6)  # W/(2μ)
    assert a.t == pytest.approx(np.asarray(r["t"]), abs=1e-9)
    assert a.margin == pytest.approx(r["margin"], abs=1e-9)
    # a backend that states the problem afresh states it at this call's load too
    other = solver.compile(uncapped_pinch(2.9, 0.5) | {"solver": "cvxpy"}).solve(load=heavier)
    assert [c["normal_force"] for c in other["contacts"]] == pytest.approx([4.0, 4.0], rel=1e-5)
