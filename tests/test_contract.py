"""The committed OpenAPI document against the live service: what one accepts, the other accepts.

Every shipped example and every documented form of a field is posted to a real ``graspopt serve``;
each spec the service answers with 200 must validate against the document's GraspSpec, and each
answer against its operation's 200 schema. Refusals that JSON Schema can state are refused by both.
Then schemathesis runs every check against the live service, with a fixed seed.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from functools import cache
from pathlib import Path
from typing import Any

import httpx
import jsonschema
import pytest
import referencing
from graspopt.solver.model.examples import example, example_names
from referencing.jsonschema import DRAFT202012

from tests.strategies import edited

ROOT = Path(__file__).resolve().parent.parent
DOCUMENT = json.loads((ROOT / "openapi" / "openapi.json").read_text())
_REGISTRY = referencing.Registry().with_resource("urn:doc", referencing.Resource(DOCUMENT, DRAFT202012))


@cache
def _validator(pointer: str) -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator({"$ref": f"urn:doc#{pointer}"}, registry=_REGISTRY)


def schema_errors(instance: Any, pointer: str) -> list[str]:
    """Why ``instance`` is not valid under the document's schema at ``pointer`` (none: it is)."""
    return [
        f"{'/'.join(map(str, e.absolute_path))}: {e.message[:200]}" for e in _validator(pointer).iter_errors(instance)
    ]


SPEC = "/components/schemas/GraspSpec"


def _operation(path: str) -> str:
    """The pointer of a POST operation in the document."""
    return f"/paths/{path.replace('~', '~0').replace('/', '~1')}/post"


def answer_schema(path: str) -> str:
    """The pointer of a POST operation's 200 answer schema in the document."""
    return _operation(path) + "/responses/200/content/application~1json/schema"


def _post(server: str, path: str, body: Any) -> httpx.Response:
    return httpx.post(f"{server}{path}", json=body, timeout=120)


def _served(server: str, path: str, body: Any, spec: dict[str, Any]) -> None:
    r = _post(server, path, body)
    assert r.status_code == 200, (path, r.text[:500])
    assert schema_errors(spec, SPEC) == [], f"{path} answered a spec the document refuses"
    assert schema_errors(r.json(), answer_schema(path)) == [], path


WELL_FORMED = example_names(well_formed=True)


@pytest.mark.parametrize("name", WELL_FORMED)
def test_every_shipped_example_is_served_and_valid_under_the_document(server, name):
    spec = example(name)
    for path in ("/v1/analyse", "/v1/solve", "/v1/scene"):
        _served(server, path, spec, spec)


@pytest.mark.parametrize("name", ["paper-4.1-preloaded", "paper-4.4-small-motion"])
def test_the_enveloped_requests_are_valid_under_the_document(server, name):
    spec = example(name)
    for path, body in (
        ("/v1/evaluate", {"spec": spec, "directions": {"sample": 3, "seed": 2}}),
        ("/v1/evaluate", {"spec": spec, "directions": [[0, 0, -1, 0, 0, 0]], "min_friction": True}),
        ("/v1/design", {"spec": spec, "loads": [[0, 0, -9.81, 0, 0, 0], {"force": [0, 1, -9.81]}]}),
        ("/v1/design", {"spec": spec, "loads": {"weight": 2.0, "orientations": [[1, 0, 0, 0]]}}),
        ("/v1/design", {"spec": spec, "loads": {"weight": 2.0, "sample": 2.0}, "objective": "max_margin"}),
    ):
        r = _post(server, path, body)
        assert r.status_code == 200, (path, r.text[:500])
        assert schema_errors(body, _operation(path) + "/requestBody/content/application~1json/schema") == []
        assert schema_errors(r.json(), answer_schema(path)) == [], path


def _forms() -> list[tuple[str, dict[str, Any]]]:
    """Each documented form of the fields that take several (docs/spec.md), on paper-4.4 (q = 3)."""
    base = example("paper-4.4")
    q = len(base["joints"])
    names = [j["name"] for j in base["joints"]]
    out = []
    for field, value in (("joint_displacement", 0.1), ("joint_torque", 0.7)):
        out += [
            (f"{field}: one number", edited(base, f"limits.{field}", value)),
            (f"{field}: a list of one", edited(base, f"limits.{field}", [value])),
            (f"{field}: one per joint", edited(base, f"limits.{field}", [value] * q)),
            (f"{field}: by name", edited(base, f"limits.{field}", {names[0]: value})),
        ]
    out += [
        ("load: a 6-vector", edited(base, "load", [0, 0, -9.81, 0, 0, 0.01])),
        ("load: force only", edited(base, "load", {"force": [0, 0, -9.81]})),
        ("normal: not unit", edited(base, "contacts.0.normal", [0, 0, 2e-200])),
        ("friction_model: pyramid", edited(base, "friction_model", {"kind": "pyramid", "facets": 6})),
        ("objective: min_force", edited(base, "objective", {"kind": "min_force", "margin": 0.5})),
    ]
    return out


@pytest.mark.parametrize("form, spec", _forms(), ids=[f for f, _ in _forms()])
def test_every_documented_form_is_served_and_valid_under_the_document(server, form, spec):
    _served(server, "/v1/solve", spec, spec)


def _without(spec: dict[str, Any], path: str) -> dict[str, Any]:
    out = json.loads(json.dumps(spec))
    node = out
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    for k in keys[:-1]:
        node = node[k]
    del node[keys[-1]]
    return out


@pytest.mark.parametrize(
    "what, spec, field",
    [
        ("a geometry contact without link", _without(example("paper-4.4"), "contacts.0.link"), "contacts[0].link"),
        (
            "a geometry contact without position",
            _without(example("paper-4.4"), "contacts.0.position"),
            "contacts[0].position",
        ),
        (
            "a hard finger without friction",
            _without(example("paper-4.4"), "contacts.0.friction"),
            "contacts[0].friction",
        ),
        ("a zero normal", edited(example("paper-4.4"), "contacts.0.normal", [0, 0.0, -0.0]), "contacts[0].normal"),
        ("a joint without stiffness", _without(example("paper-4.4"), "joints.0.stiffness"), "joints[0].stiffness"),
        (
            "min_force without a margin",
            edited(example("paper-4.4"), "objective", {"kind": "min_force"}),
            "objective.margin",
        ),
        ("an unknown solver", edited(example("paper-4.4"), "solver", "gurobi"), "solver"),
        ("a link with no joints", edited(example("paper-4.2"), "joints", []), "contacts[0].link"),
        ("a URDF file path", edited(example("allegro-power"), "robot.urdf", "hand.urdf"), "robot.urdf"),
        ("an unshipped robot", edited(example("allegro-power"), "robot.urdf", "graspopt:shadow"), "robot.urdf"),
        (
            "a configuration key that is no name",
            edited(example("allegro-power"), "robot.configuration", {"joint_12.0": 0.3, "bad\x01": 0.1}),
            "robot.configuration.bad\x01.[key]",
        ),
    ],
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_what_the_schema_can_refuse_both_refuse(server, what, spec, field):
    assert schema_errors(spec, SPEC), f"the document takes {what}"
    r = _post(server, "/v1/solve", spec)
    assert r.status_code == 422, what
    assert field in [e["field"] for e in r.json()["errors"]], r.json()


def test_what_the_server_answers_malformed_is_not_a_spec_answer(server):
    """The CLI's malformed example is not served as a spec: an answer of /v1/examples is one."""
    assert schema_errors(example("bad-normal"), SPEC)
    assert httpx.get(f"{server}/v1/examples/bad-normal").status_code == 404
    for name in httpx.get(f"{server}/v1/examples").json():
        assert schema_errors(httpx.get(f"{server}/v1/examples/{name}").json(), SPEC) == [], name


# --- schemathesis, every check, a fixed seed and no example database or cache (the cases are the
# same on every run: a database in .schemathesis/ would replay one machine's finds first) -------

#: Refusals of schema-valid requests that JSON Schema cannot state, each said by the description
#: of the field it names (a size that follows the contacts or joints, a name that refers to another,
#: an option given both in the query and in the body).
CROSS_FIELD = [
    r"contacts\[\d+\]\.link: no link .*",  # Contact.link: one of joints[].name
    r"joints\[\d+\]\.parent: no joint .*",  # Joint.parent
    r"(contacts|joints)\[\d+\]\.name: duplicate name .*",  # Contact.name, Joint.name: unique
    r"(matrices\.[GJK]|stiffness_matrix)(\[\d+\])?: expected \d+ (rows|columns), got \d+",  # Matrices, stiffness
    r"matrices\.joint_(names|types|stiffness): expected \d+ .*",  # per column of J
    r"(matrices\.K|stiffness_matrix): (must be symmetric|must be positive definite|condition number .*)",
    r"current_forces: expected \d+ components \(l\), got \d+",
    r"limits\.joint_(torque|displacement)(\.\S+)?: (expected 1 or \d+ bounds.*|no joint .*)",
    r"objective\.joint_weights: expected \d+ weights .*",
    r"limits\.normal_force: upper bound .* is below lower bound .*",
]
OPTIONS_TWICE = r"\w+: give the options in the body beside \"spec\", or in the query with a bare spec"


def _refusals(output: str) -> list[str]:
    """The one-line messages of the 422 answers schemathesis printed."""
    return [json.loads(m)["message"] for m in re.findall(r"\[422\] Unprocessable Content:\s+`(\{.*?\})`", output)]


def test_schemathesis_with_every_check_against_the_live_service(server, tmp_path):
    report = tmp_path / "st.json"
    run = subprocess.run(
        [str(Path(sys.executable).parent / "st"), "--config-file", str(ROOT / "schemathesis.toml"), "--no-color",
         "run", f"{server}/openapi.json", "--checks", "all", "-n", "15", "--seed", "1", "--generation-database",
         "none", "--max-response-time", "10", "--report", "json", "--report-json-path", str(report)],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,  # its caches, .schemathesis/, go there
    )  # fmt: skip
    result = json.loads(report.read_text())
    assert result["errors"] == [], run.stdout[-3000:]
    codes = {f["code"] for f in result["failures"]}
    assert codes <= {"ST202"}, run.stdout[-5000:]
    for message in _refusals(run.stdout):
        for said in message.removeprefix("spec.").split("; "):
            said = said.removeprefix("spec.")
            assert any(re.fullmatch(p, said) for p in [*CROSS_FIELD, OPTIONS_TWICE]), said
