"""What moves (docs/method.md, what moves): the object's whole displacement from the reference
state, split into the load change's part and the active part, and the joints' actual motion
beside their set-points' change, each against the linear model written from its definitions."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import parse_spec
from graspopt.solver.model.examples import example
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests import reference_matrices
from tests.strategies import solve_specs

#: Servo stiffness [N/m], contact compliance [m/N] and squeeze [N] of the jaw below.
SERVO, CONTACT, SQUEEZE = 2000.0, 1e-4, 40.0


def parallel_jaw(load: list[float] | None = None) -> dict[str, Any]:
    """Two prismatic jaws closing along ±x on a box 8 cm wide, soft pads (μ 0.5), each servo
    2000 N/m and each pad 1e-4 m/N; they must press 40 N (``normal_force`` ≥ 40), and the
    small-motion threshold is 5 mm."""
    pad = {"model": "soft_finger", "friction": 0.5, "torsional_friction": 0.005,
           "compliance": {"linear": CONTACT, "angular": 0.1}}  # fmt: skip
    return {
        "name": "parallel jaw",
        "joints": [
            {"name": "left", "type": "prismatic", "axis": [1, 0, 0], "stiffness": SERVO},
            {"name": "right", "type": "prismatic", "axis": [-1, 0, 0], "stiffness": SERVO},
        ],
        "contacts": [
            {"name": "l", "link": "left", "position": [-0.04, 0, 0], "normal": [1, 0, 0], **pad},
            {"name": "r", "link": "right", "position": [0.04, 0, 0], "normal": [-1, 0, 0], **pad},
        ],
        "load": {"force": load or [0.0, 0.0, 0.0]},
        "objective": {"kind": "min_force", "margin": 0.0},
        "limits": {"normal_force": [SQUEEZE, None]},
        "linear_model": {"max_translation": 0.005},
    }


def test_a_jaw_whose_set_point_closes_24_mm_moves_4_mm_and_is_inside_the_model():
    """40 N through the servo (2000 N/m) and the pad (1e-4 m/N) in series: the set-point closes
    40 × (1/2000 + 1e-4) = 24 mm, the servo's spring winds up 20 mm, the jaw moves 4 mm."""
    r = solver.solve(parallel_jaw())
    assert r["status"] == "optimal", r["message"]
    assert [c["normal_force"] for c in r["contacts"]] == pytest.approx([SQUEEZE] * 2, rel=1e-6)
    assert r["joint_displacement"] == pytest.approx([SQUEEZE * (1 / SERVO + CONTACT)] * 2, rel=1e-6)
    assert r["joint_motion"] == pytest.approx([SQUEEZE * CONTACT] * 2, rel=1e-6)
    v = r["validity"]
    assert v["joints_judged"] == "motion" and v["max_prismatic_displacement"] == pytest.approx(0.004, rel=1e-6)
    assert v["linear_model_ok"] is True and v["warnings"] == []


def test_a_box_held_against_gravity_sinks_by_the_pads_tangential_compliance():
    """9.81 N down, carried by the two pads' tangential springs (1e-4 m/N each; the jaws slide
    along x only): the box sinks 9.81 × 1e-4 / 2 m, all of it the load's part."""
    r = solver.solve(parallel_jaw([0.0, 0.0, -9.81]))
    assert r["status"] == "optimal", r["message"]
    sink = -9.81 * CONTACT / 2
    assert r["object_displacement"] == pytest.approx([0, 0, sink, 0, 0, 0], abs=1e-12)
    parts = r["object_displacement_parts"]
    assert parts["load"] == pytest.approx([0, 0, sink, 0, 0, 0], abs=1e-12)
    assert parts["active"] == pytest.approx([0] * 6, abs=1e-12)


def test_with_current_forces_the_reference_is_their_state():
    """Measured forces that already balance the load: the load moves nothing from that state."""
    held = solver.solve(parallel_jaw([0.0, 0.0, -9.81]))
    again = solver.solve(parallel_jaw([0.0, 0.0, -9.81]) | {"current_forces": held["t"]})
    assert again["object_displacement_parts"]["load"] == pytest.approx([0] * 6, abs=1e-9)
    assert again["joint_displacement"] == pytest.approx([0, 0], abs=1e-9)


def test_a_matrix_form_grasp_judges_the_set_points_and_says_so():
    """K given whole: the servos' share of it is not known, so there is no joint motion."""
    spec = parallel_jaw()
    m = reference_matrices.geometry(parse_spec(spec))
    matrices = {"G": m["G"].tolist(), "J": m["J"].tolist(), "K": m["K"].tolist(), "joint_types": ["prismatic"] * 2}
    given_whole = {k: v for k, v in spec.items() if k not in ("joints", "contacts")}
    contacts = [{k: v for k, v in c.items() if k not in ("link", "position", "compliance")} for c in spec["contacts"]]
    r = solver.solve(given_whole | {"matrices": matrices, "contacts": contacts})
    assert r["joint_motion"] is None and r["validity"]["joints_judged"] == "set_point"
    assert r["validity"]["linear_model_ok"] is False
    assert r["validity"]["warnings"][0].startswith("the set-point of joint j1 moves 0.024 m")


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(solve_specs(max_contacts=5), st.booleans(), st.integers(0, 2**31 - 1))
def test_the_displacements_are_the_linear_models_own(spec, with_current, seed):
    """From the definitions, on matrices built independently (tests/reference_matrices.py):
    ``t − t_c = K (J Δq − G^T Δu)`` with ``Δu`` the whole reported displacement, its load part
    ``(G K G^T)^{-1} Δw``, and the joints' motion ``Δq − C_q J^T (t − t_c)``."""
    spec = copy.deepcopy(spec)
    spec.pop("friction_model", None)
    s = parse_spec(spec)
    m = reference_matrices.geometry(s)
    G, J, K = m["G"], m["J"], m["K"]
    assume(J.shape[1] and np.linalg.matrix_rank(G, tol=1e-9 * np.abs(G).max()) == 6)
    current = None
    if with_current:  # a measured state: some forces that balance some other load
        current = np.random.default_rng(seed).normal(size=G.shape[1]) * 3.0
        spec["current_forces"] = current.tolist()
    r = solver.solve(spec)
    assume(r["status"] == "optimal" and r["analysis"]["load_balanced"])
    t, dq, du = (np.array(r[k]) for k in ("t", "joint_displacement", "object_displacement"))
    t_c = np.zeros_like(t) if current is None else current
    scale = 1.0 + np.abs(t).max() + np.abs(t_c).max()
    change = K @ (J @ dq - G.T @ du)
    np.testing.assert_allclose(change, t - t_c, rtol=0, atol=1e-6 * scale * max(1.0, m["length_scale"]))
    dw = s.wrench() + G @ t_c
    load = np.linalg.solve(G @ K @ G.T, dw)
    parts = r["object_displacement_parts"]
    size = np.abs(load).max() + np.abs(du).max() + 1e-12
    np.testing.assert_allclose(parts["load"], load, rtol=1e-6, atol=1e-7 * size)
    np.testing.assert_allclose(np.add(parts["load"], parts["active"]), du, rtol=1e-6, atol=1e-7 * size)
    servo = np.array([1.0 / j.stiffness for j in s.joints])
    wound = servo * (J.T @ (t - t_c))
    motion = np.array(r["joint_motion"])
    gain = np.abs(dq).max() + np.abs(wound).max()
    np.testing.assert_allclose(motion, dq - wound, rtol=0, atol=1e-6 * gain + 1e-9 * scale * servo.max())


@pytest.mark.parametrize("name", ["parallel-jaw", "parallel-jaw-flipped", "paper-4.1-preloaded"])
def test_an_object_that_cannot_move_is_reported_still_not_moved_by_round_off(name):
    """Squeezing a symmetric jaw, or a preload, moves no object: its displacement parts are 0,
    not 1e-18 (docs/results.md, round-off), whatever the objective."""
    for kind in ("max_margin", "min_change"):
        spec = example(name) | {"objective": {"kind": kind}}
        r = solver.solve(spec)
        parts = r["object_displacement_parts"]
        scale = max(abs(v) for v in [*r["object_displacement"], *parts["load"], *parts["active"]]) or 1.0
        for part in ("load", "active"):
            assert all(v == 0.0 or abs(v) > 1e-9 * scale for v in parts[part]), (kind, part, parts[part])
