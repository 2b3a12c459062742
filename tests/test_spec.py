"""Every malformed spec is refused at the boundary, with its field named."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SpecError, analyse, parse_spec
from graspopt.solver.model.examples import example

from tests.strategies import edited


def base() -> dict:
    return copy.deepcopy(example("paper-4.2"))


def refused(spec: dict | str) -> str:
    with pytest.raises(SpecError) as info:
        parse_spec(spec)
    return str(info.value)


def edit(path: str, value) -> dict:
    """The 4.2 spec with one field replaced; ``path`` like ``contacts.1.normal``."""
    return edited(base(), path, value)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("contacts.1.normal", [0, 0, 0], r"contacts\[1\]\.normal: must be a non-zero vector"),
        ("contacts.1.normal", [0, 1], r"contacts\[1\]\.normal: must have 3 numbers"),
        ("joints.0.axis", [0, 0, 0], r"joints\[0\]\.axis: must be a non-zero vector"),
        (
            "contacts.0.link",
            "j9",
            r"contacts\[0\]\.link: no link 'j9': a link is named by the joint that moves it \(joints: ",
        ),
        ("joints.1.parent", "nope", r"joints\[1\]\.parent: no joint 'nope' \(joints: j1, j2\), or null for the base"),
        ("joints.0.parent", "j2", r"joints\[0\]\.parent: joint tree has a cycle"),
        ("joints.0.parent", "j1", r"joints\[0\]\.parent: joint tree has a cycle"),
        ("joints.1.name", "j1", r"joints\[1\]\.name: duplicate name 'j1'"),
        ("contacts.2.name", "c1", r"contacts\[2\]\.name: duplicate name 'c1'"),
        ("contacts.0.friction", 0.0, r"contacts\[0\]\.friction: Input should be greater than 0"),
        ("contacts.0.friction", -0.3, r"contacts\[0\]\.friction: Input should be greater than 0"),
        ("contacts.0.friction", None, r"contacts\[0\]\.friction: required for a soft_finger contact"),
        ("contacts.0.torsional_friction", None, r"contacts\[0\]\.torsional_friction: required for a soft_finger"),
        ("contacts.0.compliance", None, r"contacts\[0\]\.compliance: required unless stiffness_matrix"),
        ("contacts.0.position", None, r"contacts\[0\]\.position: required in the geometry form"),
        ("contacts.0.model", "sticky", r"contacts\[0\]\.model: Input should be 'frictionless'"),
        ("joints.0.stiffness", None, r"joints\[0\]\.stiffness: required unless stiffness_matrix"),
        ("joints.0.stiffness", -1.0, r"joints\[0\]\.stiffness: Input should be greater than or equal to 0.000000001"),
        (
            "contacts.0.position",
            [0, 1e12, 0],
            r"contacts\[0\]\.position\[1\]: Input should be less than or equal to 1000000000",
        ),
        ("joints.0.type", "spherical", r"joints\[0\]\.type: Input should be 'revolute' or 'prismatic'"),
        ("current_forces", [0.0] * 11, r"current_forces: expected 12 components \(l\), got 11"),
        ("load", [0.0, 0.0, -9.81], r"load: a load as a list has 6 numbers, got 3; give \{\"force\""),
        ("load", "heavy", r"^load: give \{\"force\": \[fx, fy, fz\], \"moment\": \[mx, my, mz\]\} or \[fx, fy"),
        ("limits", 3, r"^limits: must be an object$"),
        ("limits.normal_force", [5.0, 1.0], r"limits.normal_force: upper bound 1.0 is below lower bound 5.0"),
        ("limits.joint_torque", [1.0, 2.0, 3.0], r"limits.joint_torque: expected 1 or 2 bounds, got 3"),
        ("limits.joint_torque", -1.0, r"limits.joint_torque\[0\]: Input should be greater than 0"),
        ("objective", {"kind": "min_force"}, r"objective.margin: required for min_force"),
        ("objective", {"kind": "fastest"}, r"objective.kind: Input should be 'max_margin'"),
        ("friction_model", {"kind": "pyramid", "facets": 2}, r"friction_model.facets: .*greater than or equal to 3"),
        ("solver", "gurobi", r"solver: unknown solver 'gurobi'"),
        ("contacts.0.normals", [0, 1, 0], r"contacts\[0\]\.normals: unknown field, did you mean normal\?"),
        ("contacts.0.frction", 0.5, r"contacts\[0\]\.frction: unknown field, did you mean friction\?"),
        ("limits.bogus", 1, r"limits\.bogus: unknown field \(the fields here: normal_force, joint_torque, "),
        (
            "load",
            {"force": [0, 0, -9.81, 0, 0, 0]},
            r"load\.force: must have 3 numbers, got 6 \(a 6-vector is the load itself: \"load\": \[fx, fy, fz, mx, my, mz\]",
        ),
        (
            "joints",
            [],
            r"contacts\[0\]\.link: no link 'j1': a link is named by the joint that moves it \(this spec has no joints\), or null for the base",
        ),
        ("contacts", [], r"contacts: List should have at least 1 item"),
        ("rank_tolerance", 0.5, r"rank_tolerance: Input should be less than 0.01"),
    ],
)
def test_malformed_field_is_named(path, value, message):
    assert refused_match(edit(path, value), message)


def refused_match(spec: dict, message: str) -> bool:
    with pytest.raises(SpecError, match=message):
        parse_spec(spec)
    return True


@pytest.mark.parametrize("bad", ["NaN", "Infinity", "-Infinity"])
def test_non_finite_numbers_are_refused_from_json_text(bad):
    text = json.dumps(base()).replace('"force": [0, 0, -9.81]', f'"force": [0, 0, {bad}]')
    assert bad in text
    assert "load.force[2]: Input should be a finite number" in refused(text)


def test_non_finite_numbers_are_refused_from_python():
    assert refused_match(edit("contacts.1.position", [0, float("nan"), 0]), r"contacts\[1\]\.position\[1\]: .*finite")


def test_normals_and_axes_are_normalised():
    spec = parse_spec(edit("contacts.0.normal", [0, 3, 0]) | {})
    assert spec.contacts[0].normal == (0.0, 1.0, 0.0)
    spec = parse_spec(edit("joints.0.axis", [2, 0, 0]))
    assert spec.joints[0].axis == (1.0, 0.0, 0.0)


def test_a_huge_spec_is_refused_not_computed():
    spec = base()
    spec["contacts"] = [spec["contacts"][0] | {"name": f"c{i}"} for i in range(5000)]
    assert "contacts: List should have at most 256 items" in refused(spec)


def test_several_errors_are_all_reported():
    spec = edit("contacts.0.link", "x")
    spec["contacts"][1]["friction"] = None
    msg = refused(spec)
    assert "contacts[0].link: no link 'x'" in msg
    assert "contacts[1].friction: required" in msg


def test_a_spec_that_is_not_an_object_is_refused():
    assert refused("[1, 2, 3]") == "spec: must be an object"
    assert refused("{not json").startswith("spec: Invalid JSON: key must be a string at line 1 column 2")
    assert refused("{}") == "contacts: Field required"


# --- stiffness and the matrix form -------------------------------------------


def matrix_form(name: str = "paper-4.2") -> dict:
    """The same grasp in matrix form, built from its geometry."""
    from graspopt.solver import grasp_matrices

    spec = example(name)
    m = grasp_matrices(parse_spec(spec))
    contacts = [
        {k: c[k] for k in ("name", "normal", "model", "friction", "torsional_friction")} for c in spec["contacts"]
    ]
    return {
        "contacts": contacts,
        "matrices": {"G": m.G.tolist(), "J": m.J.tolist(), "K": m.K.tolist()},
        "load": spec["load"],
    }


def test_matrix_form_gives_the_same_analysis():
    geo, mat = analyse(example("paper-4.2")), analyse(matrix_form())
    for key in ("l", "q", "rank_G", "h", "e", "p"):
        assert geo[key] == mat[key]
    assert np.allclose(geo["E"], mat["E"], atol=1e-9)


def test_matrix_form_shapes_are_checked():
    spec = matrix_form()
    spec["matrices"]["G"] = spec["matrices"]["G"][:5]
    assert "matrices.G: expected 6 rows, got 5" in refused(spec)
    spec = matrix_form()
    spec["matrices"]["J"][3] = [0.0]
    assert "matrices.J[3]: expected 2 columns, got 1" in refused(spec)
    spec = matrix_form()
    spec["matrices"]["joint_names"] = ["a"]
    assert "matrices.joint_names: expected 2 names" in refused(spec)
    spec = matrix_form()
    spec["joints"] = example("paper-4.2")["joints"]
    assert "joints: not allowed with matrices" in refused(spec)


def test_stiffness_matrix_must_be_symmetric_positive_definite():
    spec = matrix_form()
    k = np.array(spec["matrices"]["K"])
    k[0, 1] += 1.0
    spec["matrices"]["K"] = k.tolist()
    assert "matrices.K: must be symmetric" in refused(spec)
    spec["matrices"]["K"] = (-np.eye(12)).tolist()
    assert "matrices.K: must be positive definite" in refused(spec)
    geo = base() | {"stiffness_matrix": np.diag([1.0] * 11 + [0.0]).tolist()}
    assert "stiffness_matrix: must be positive definite" in refused(geo)
    geo = base() | {"stiffness_matrix": np.eye(3).tolist()}
    assert "stiffness_matrix: expected 12 rows, got 3" in refused(geo)


def test_given_stiffness_matrix_replaces_compliances():
    from graspopt.solver import grasp_matrices

    k = grasp_matrices(parse_spec(base())).K
    spec = base() | {"stiffness_matrix": k.tolist()}
    for c in spec["contacts"]:
        del c["compliance"]
    for j in spec["joints"]:
        del j["stiffness"]
    a = analyse(spec)
    assert (a["e"], a["p"]) == (2, 4)


def test_an_ill_conditioned_stiffness_matrix_is_refused():
    spec = matrix_form()
    spec["matrices"]["K"] = np.diag([1e15] + [1e-15] * 11).tolist()
    assert "matrices.K: condition number 1e+30 is above 1e+12: check its units" in refused(spec)


def test_a_load_may_be_the_6_vector_the_handle_takes():
    """[fx, fy, fz, mx, my, mz] is the same load as {force, moment}: the same spec, the same answer."""
    spec = base() | {"load": {"force": [0.5, 0.0, -9.81], "moment": [0.0, 0.01, 0.0]}}
    vector = base() | {"load": [0.5, 0.0, -9.81, 0.0, 0.01, 0.0]}
    assert parse_spec(vector) == parse_spec(spec)
    a, b = solver.solve(spec), solver.solve(vector)
    assert b["status"] == a["status"] and b["margin"] == pytest.approx(a["margin"], rel=1e-9)
