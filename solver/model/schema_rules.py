"""What JSON Schema can say of the spec's cross-field rules, for the OpenAPI document.

The models validate with pydantic and :func:`graspopt.solver.model.checks.cross_errors`; these
functions only add to the JSON Schema the models publish, so that a client that validates against
the document refuses what the server refuses wherever JSON Schema (2020-12, OpenAPI 3.1) can say
it: a field required by another's value (``if``/``then``), a non-zero vector, a number where a list
is also taken. What it cannot say (a name that refers to another, a matrix sized by the contacts, a
positive-definite matrix, an upper bound above a lower one) each field's description states, and
the server's refusal names the field.
"""

from __future__ import annotations

import re
from importlib import resources
from typing import Any

Schema = dict[str, Any]

#: Not [0, 0, 0]: some entry is not 0 (JSON numbers compare by value: 0, 0.0 and -0.0 alike). A
#: direction needs a length; said as ``contains`` rather than ``not`` of the zero vector, which
#: generators of test data (schemathesis) can draw from.
NOT_ZERO: Schema = {"contains": {"not": {"const": 0}}}


def given(*fields: str, type_: str | None = None) -> Schema:
    """The object has each of ``fields``, not null (of JSON type ``type_`` where given)."""
    value: Schema = {"type": type_} if type_ else {"not": {"type": "null"}}
    return {"required": list(fields), "properties": {f: value for f in fields}}


def absent(field: str) -> Schema:
    """The object has no ``field``, or has it null."""
    return {"anyOf": [{"not": {"required": [field]}}, {"properties": {field: {"type": "null"}}}]}


def nonzero_vector(schema: Schema) -> None:
    """A 3-vector that must have a length (it is normalised)."""
    schema.update(NOT_ZERO)


def required_by_form(schema: Schema) -> None:
    """A field whose omission is not null in every form: no default in the document (the spec's
    ``if``/``then`` says where it is required)."""
    schema.pop("default", None)


def closed_keys(schema: Schema) -> None:
    """A map keyed by names: a key that is not a name (a control character in it) is refused, as
    the server refuses it (pydantic states the key's pattern as ``patternProperties``, which leaves
    other keys free)."""
    for node in _nodes(schema):
        if "patternProperties" in node:
            node["additionalProperties"] = False


def _nodes(schema: Any) -> list[Schema]:
    """``schema`` and every schema nested in it."""
    if isinstance(schema, dict):
        return [schema, *(n for v in schema.values() for n in _nodes(v))]
    if isinstance(schema, list):
        return [n for v in schema for n in _nodes(v)]
    return []


def one_number_or(schema: Schema) -> None:
    """Joint bounds also take one number, for every joint (made a list of one before validation);
    by name, the keys are names."""
    number = {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1e9}
    schema["anyOf"] = [number, *schema["anyOf"]]
    closed_keys(schema)


def compliance_rules(schema: Schema) -> None:
    """``linear``, or ``normal`` and ``tangential``: one of the two, never both."""
    schema["oneOf"] = [
        {"allOf": [given("linear", type_="number"), absent("normal"), absent("tangential")]},
        {"allOf": [given("normal", "tangential", type_="number"), absent("linear")]},
    ]


def _model_is(*models: str) -> Schema:
    return {"required": ["model"], "properties": {"model": {"enum": list(models)}}}


def contact_rules(schema: Schema) -> None:
    """What a contact's model needs: μ for hard and soft fingers (the default model is a hard
    finger), γ for a soft finger, and the rotational compliance its moments need."""
    schema["allOf"] = [
        {"if": _model_is("frictionless", "complete"), "else": given("friction", type_="number")},
        {"if": _model_is("soft_finger"), "then": given("torsional_friction", type_="number")},
        {
            "if": _model_is("complete"),
            "then": {"properties": {"compliance": {"anyOf": [{"type": "null"}, given("angular", type_="number")]}}},
        },
        {
            "if": _model_is("soft_finger"),
            "then": {
                "properties": {
                    "compliance": {
                        "anyOf": [
                            {"type": "null"},
                            given("angular", type_="number"),
                            given("torsional", type_="number"),
                        ]
                    }
                }
            },
        },
    ]


def objective_rules(schema: Schema) -> None:
    """min_force keeps a stated margin."""
    schema["if"] = {"required": ["kind"], "properties": {"kind": {"const": "min_force"}}}
    schema["then"] = given("margin", type_="number")


def _each(field: str, rule: Schema) -> Schema:
    return {"properties": {field: {"items": rule}}}


def spec_rules(schema: Schema) -> None:
    """The three forms (docs/spec.md): matrices, robot, or joints; and what each requires.

    * matrix form: no joints and no stiffness_matrix; with ``matrices.joint_stiffness`` each
      contact gives its compliance;
    * URDF form: no joints; ``robot.joint_stiffness`` unless stiffness_matrix;
    * geometry and URDF forms: each contact gives ``link`` (null = the base) and ``position``;
      unless stiffness_matrix, each contact its compliance and (geometry form) each joint its
      stiffness; a geometry form without joints has every contact on the base.
    """
    no_joints = {"properties": {"joints": {"maxItems": 0}}}
    matrices, robot, k_given = given("matrices"), given("robot"), given("stiffness_matrix")
    compliant = _each("contacts", given("compliance", type_="object"))
    placed = _each("contacts", {"allOf": [{"required": ["link"]}, given("position", type_="array")]})
    # a geometry-form link names one of the joints (which JSON Schema cannot check): with none, the base
    no_joint = {"anyOf": [{"not": {"required": ["joints"]}}, no_joints]}
    on_joints = {"if": no_joint, "then": _each("contacts", {"properties": {"link": {"type": "null"}}})}
    schema["allOf"] = [
        {"not": {"allOf": [matrices, robot]}},
        {
            "if": matrices,
            "then": {
                "allOf": [
                    no_joints,
                    absent("stiffness_matrix"),
                    {
                        "if": {"properties": {"matrices": given("joint_stiffness")}},
                        "then": compliant,
                    },
                ]
            },
            "else": {"allOf": [placed, {"if": k_given, "else": compliant}, {"if": robot, "else": on_joints}]},
        },
        {
            "if": robot,
            "then": {
                "allOf": [
                    no_joints,
                    {"if": k_given, "else": {"properties": {"robot": given("joint_stiffness")}}},
                ]
            },
        },
        {"if": k_given, "else": _each("joints", given("stiffness", type_="number"))},
    ]


def matrices_rules(schema: Schema) -> None:
    """``K``, or ``joint_stiffness`` (K built from it), not both."""
    schema["oneOf"] = [
        {"allOf": [given("K"), absent("joint_stiffness")]},
        {"allOf": [given("joint_stiffness"), absent("K")]},
    ]


def known(*names: str) -> Any:
    """A string field that takes one of ``names`` (refused, with the list, otherwise)."""

    def add(schema: Schema) -> None:
        schema["enum"] = list(names)

    return add


def urdf_rule(schema: Schema) -> None:
    """A request's robot.urdf: the URDF text, or a shipped robot by name (a file path is a local
    caller's, which the service refuses: a request may not name the server's files)."""
    files = resources.files("graspopt.solver.data").joinpath("robots").iterdir()
    names = sorted(f.name[: -len(".urdf")] for f in files if f.name.endswith(".urdf"))
    schema["pattern"] = "<robot|^graspopt:(" + "|".join(re.escape(n) for n in names) + ")$"
