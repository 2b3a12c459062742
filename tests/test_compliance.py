"""Contact compliance split along the normal, and the matrix form's K built from the joints'
stiffness: against C_s and K written here from their definitions (docs/spec.md, compliance)."""

from __future__ import annotations

import numpy as np
import pytest
from graspopt.solver import SpecError, grasp_matrices, parse_spec, solve
from hypothesis import given, settings
from hypothesis import strategies as st

from .strategies import grasp_specs

SIZE = {"frictionless": 1, "hard_finger": 3, "soft_finger": 4, "complete": 6}


def _split(draw: st.DrawFn, contact: dict) -> dict:
    """The contact's compliance split: normal, tangential and (for moments) torsional."""
    linear, angular = contact["compliance"]["linear"], contact["compliance"]["angular"]
    ratio = draw(st.sampled_from([1e-3, 0.3, 1.0, 4.0]))
    return contact | {"compliance": {"normal": linear, "tangential": ratio * linear, "angular": angular,
                                     "torsional": draw(st.sampled_from([0.5, 2.0])) * angular}}  # fmt: skip


@st.composite
def split_specs(draw: st.DrawFn) -> dict:
    spec = draw(grasp_specs())
    return spec | {"contacts": [_split(draw, c) for c in spec["contacts"]]}


def structural_block(contact) -> np.ndarray:
    """C_s's block of a contact from the definitions: c_t I + (c_n − c_t) n nᵀ on the force, the
    normal's share only for a frictionless contact; c_a I + (c_τ − c_a) n nᵀ on the moments, c_τ
    alone on a soft finger's moment about the normal."""
    n, c = np.asarray(contact.normal), contact.compliance
    nn = np.outer(n, n)
    force = c.tangential * np.eye(3) + (c.normal - c.tangential) * nn
    moment = c.angular * np.eye(3) + (c.torsional - c.angular) * nn
    size = SIZE[contact.model]
    if size == 1:
        return np.array([[c.normal]])
    out = np.zeros((size, size))
    out[:3, :3] = force
    if size == 4:
        out[3, 3] = c.torsional
    if size == 6:
        out[3:, 3:] = moment
    return out


@settings(max_examples=60, deadline=None)
@given(split_specs())
def test_split_compliance_gives_the_stiffness_of_its_definition(spec):
    s = parse_spec(spec)
    m = grasp_matrices(s)
    C = np.zeros((s.l, s.l))
    for c, blk in zip(s.contacts, m.blocks, strict=True):
        C[blk, blk] = structural_block(c)
    servo = np.array([1.0 / j.stiffness for j in s.joints])
    C += (m.J * servo) @ m.J.T
    np.testing.assert_allclose(m.compliance, C, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(m.K @ C, np.eye(s.l), atol=1e-6)


def test_isotropic_split_is_the_linear_compliance():
    """normal = tangential is linear: the same K bit for bit where the arithmetic is the same."""
    spec = _paper("paper-4.2")
    split = [c | {"compliance": {"normal": c["compliance"]["linear"], "tangential": c["compliance"]["linear"],
                                 "angular": c["compliance"]["angular"]}} for c in spec["contacts"]]  # fmt: skip
    a, b = grasp_matrices(parse_spec(spec)), grasp_matrices(parse_spec(spec | {"contacts": split}))
    np.testing.assert_allclose(b.K, a.K, rtol=1e-12)


def _paper(name: str) -> dict:
    from graspopt.solver import example

    return example(name)


@settings(max_examples=40, deadline=None)
@given(split_specs())
def test_matrix_form_with_joint_stiffness_is_the_geometry_form(spec):
    """G and J given, K built from the joints' stiffness and the contacts' compliance: the same K,
    the same answer, and the joints' actual motion known as in the geometry form."""
    s = parse_spec(spec)
    m = grasp_matrices(s)
    contacts = [{k: v for k, v in c.items() if k not in ("link", "position")} for c in spec["contacts"]]
    matrix_form = {k: v for k, v in spec.items() if k != "joints"} | {
        "contacts": contacts,
        "matrices": {
            "G": m.G.tolist(),
            "J": m.J.tolist(),
            "joint_names": [j.name for j in s.joints],
            "joint_types": [j.type for j in s.joints],
            "joint_stiffness": [j.stiffness for j in s.joints],
        },
    }
    mm = grasp_matrices(parse_spec(matrix_form))
    np.testing.assert_allclose(mm.K, m.K, rtol=1e-9, atol=1e-9 * np.abs(m.K).max())
    np.testing.assert_allclose(mm.servo_compliance, m.servo_compliance, rtol=1e-15)
    a, b = solve(spec), solve(matrix_form)
    assert a["status"] == b["status"]
    if a["t"] is not None and a["status"] == "optimal":
        scale = max(1.0, float(np.abs(a["t"]).max()))
        np.testing.assert_allclose(b["t"], a["t"], atol=1e-6 * scale)
        assert (a["joint_motion"] is None) == (b["joint_motion"] is None)


def _matrix_spec(**matrices) -> dict:
    contact = {"name": "c0", "normal": [0, 0, 1], "model": "frictionless"}
    G = [[0.0], [0.0], [1.0], [0.0], [0.0], [0.0]]
    return {"contacts": [contact], "matrices": {"G": G, "J": [[0.01]], **matrices}}


@pytest.mark.parametrize(
    ("compliance", "model", "message"),
    [
        ({"linear": 1e-4, "normal": 1e-4, "tangential": 1e-5}, "hard_finger",
         r"contacts\[0\]\.compliance\.linear: give linear, or normal and tangential, not both"),
        ({"normal": 1e-4}, "hard_finger", r"contacts\[0\]\.compliance\.tangential: required"),
        ({"tangential": 1e-4}, "hard_finger", r"contacts\[0\]\.compliance\.normal: required"),
        ({}, "hard_finger", r"contacts\[0\]\.compliance\.linear: required: give linear, or normal and tangential"),
        ({"linear": 1e-4}, "soft_finger", r"contacts\[0\]\.compliance\.angular: required for a soft_finger contact"),
        ({"linear": 1e-4, "torsional": 0.1}, "complete",
         r"contacts\[0\]\.compliance\.angular: required for a complete contact"),
    ],
)  # fmt: skip
def test_a_compliance_that_misses_what_its_model_needs_is_refused_by_field(compliance, model, message):
    spec = _paper("paper-4.2")
    contact = spec["contacts"][0] | {"model": model, "compliance": compliance, "torsional_friction": 0.01}
    with pytest.raises(SpecError, match=message):
        parse_spec(spec | {"contacts": [contact, *spec["contacts"][1:]]})


def test_a_soft_finger_takes_its_torsional_compliance_alone():
    spec = _paper("paper-4.2")
    contact = spec["contacts"][0] | {"model": "soft_finger", "torsional_friction": 0.01,
                                     "compliance": {"linear": 1e-4, "torsional": 0.2}}  # fmt: skip
    parse_spec(spec | {"contacts": [contact, *spec["contacts"][1:]]})


def test_the_matrix_form_needs_K_or_the_joints_stiffness_and_not_both():
    with pytest.raises(SpecError, match=r"matrices\.K: required unless matrices\.joint_stiffness is given"):
        parse_spec(_matrix_spec())
    with pytest.raises(SpecError, match=r"matrices\.joint_stiffness: give K, or joint_stiffness"):
        parse_spec(_matrix_spec(K=[[1000.0]], joint_stiffness=[10.0]))
    with pytest.raises(SpecError, match=r"contacts\[0\]\.compliance: required with matrices\.joint_stiffness"):
        parse_spec(_matrix_spec(joint_stiffness=[10.0]))
    with pytest.raises(SpecError, match=r"matrices\.joint_stiffness: expected 1 stiffnesses \(columns of J\), got 2"):
        parse_spec(_matrix_spec(joint_stiffness=[10.0, 20.0]))
