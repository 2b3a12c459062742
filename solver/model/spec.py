"""The grasp spec: the one JSON document every surface reads (docs/spec.md).

Everything is checked here, at the boundary: :class:`GraspSpec` is the schema (:mod:`.schema`:
the models, with the per-field rules as pydantic constraints) with the checks across fields
(:mod:`.checks`: names, references, shapes, positive-definiteness), whose errors carry the
exact field path so that a message reads ``contacts[2].link: no link 'j9': …``. Below them,
the reading of pydantic's errors as field paths, and :func:`validate_spec`.
"""

from __future__ import annotations

import difflib
from typing import Any

from pydantic import (
    BaseModel,
    ValidationError,
    ValidationInfo,
    model_validator,
)
from pydantic_core import PydanticCustomError

from .checks import cross_errors
from .errors import SpecError
from .schema import BY_NAME, PER_JOINT, PRINTABLE, SpecSchema


class GraspSpec(SpecSchema):
    """A grasp to analyse or optimise (docs/spec.md).

    Beyond what the schema states: names are unique (contacts, joints), each name refers to one
    that exists (a contact's link, a joint's parent, bounds by joint name), the joints form a tree,
    and every size follows the contacts and joints (docs/spec.md, rules); the server's refusal
    names the field."""

    @model_validator(mode="after")
    def _check(self, info: ValidationInfo) -> GraspSpec:
        # robot.urdf may name a file only when the caller says so (validate_spec does): the spec
        # remembers it for the step that reads the URDF
        self._urdf_paths = bool((info.context or {}).get("urdf_paths"))
        errors = cross_errors(self)
        if errors:
            raise PydanticCustomError(
                "invalid_spec", "; ".join(f"{f}: {m}" for f, m in errors), {"errors": [list(e) for e in errors]}
            )
        return self


# --- reading pydantic's errors, and validation -----------------------------


def field_path(loc: tuple[Any, ...]) -> str:
    """Render a pydantic location as ``contacts[2].normal[0]``."""
    out = ""
    for part in loc:
        if part in (PER_JOINT, BY_NAME):  # which shape of a joint bound: not a field
            continue
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _fields_at(loc: tuple[Any, ...]) -> list[str]:
    """The field names of the spec model at ``loc`` (a location inside a spec), or none."""
    model: Any = GraspSpec
    for part in loc:
        if isinstance(part, int) or part in (PER_JOINT, BY_NAME):
            continue
        field = model.model_fields.get(part) if isinstance(model, type) and issubclass(model, BaseModel) else None
        if field is None:
            return []
        model = next((t for t in _types_in(field.annotation) if issubclass(t, BaseModel)), None)
    return list(model.model_fields) if isinstance(model, type) and issubclass(model, BaseModel) else []


def _types_in(annotation: Any) -> list[type]:
    """The classes an annotation names, through unions, lists and Annotated."""
    if isinstance(annotation, type):
        return [annotation]
    return [t for arg in getattr(annotation, "__args__", ()) for t in _types_in(arg)]


def _unknown_field(loc: tuple[Any, ...]) -> str:
    """What to say of a field the model does not have: the nearest it has, or all of them."""
    given, known = str(loc[-1]), _fields_at(loc[:-1])
    close = difflib.get_close_matches(given, known, n=2, cutoff=0.6)
    if close:
        return f"unknown field, did you mean {' or '.join(close)}?"
    return f"unknown field (the fields here: {', '.join(known)})" if known else "unknown field"


def _wrong_length(err: Any) -> str:
    """A fixed-length vector (force, position, …) of the wrong length, in the spec's words."""
    ctx, loc = err["ctx"], err["loc"]
    said = f"must have {ctx['max_length']} numbers, got {ctx['actual_length']}"
    if loc[:1] == ("load",) and ctx["actual_length"] == 6:
        said += ' (a 6-vector is the load itself: "load": [fx, fy, fz, mx, my, mz] [N, N·m])'
    return said


def _is_wrong_length(err: Any) -> bool:
    return err["type"] in ("too_long", "too_short") and err.get("ctx", {}).get("field_type") == "Tuple"


def spec_errors(exc: ValidationError) -> list[tuple[str, str]]:
    """``(field, message)`` pairs of a validation error, cross-field ones unpacked."""
    out: list[tuple[str, str]] = []
    for err in exc.errors(include_url=False):
        if err["type"] == "extra_forbidden":
            out.append((field_path(err["loc"]), _unknown_field(err["loc"])))
        elif _is_wrong_length(err):
            out.append((field_path(err["loc"]), _wrong_length(err)))
        elif err["type"] == "invalid_spec":
            out += [(f, m) for f, m in err["ctx"]["errors"]]
        elif err["type"] == "string_pattern_mismatch" and err["ctx"].get("pattern") == PRINTABLE:
            out.append((field_path(err["loc"]), "must not contain control characters"))
        elif err["type"] == "missing" and err["loc"] and isinstance(err["loc"][-1], int):  # a short vector
            out.append((field_path(err["loc"][:-1]), "must have 3 numbers"))
        elif err["type"] == "model_type":  # pydantic names its class ("… or instance of Limits")
            out.append((field_path(err["loc"]) or "spec", "must be an object"))
        else:
            out.append((field_path(err["loc"]) or "spec", err["msg"]))
    return out


def validate_spec(data: GraspSpec | dict[str, Any] | str | bytes) -> GraspSpec:
    """Validate a spec given as a model, a dict or JSON text (as a local caller:
    ``robot.urdf`` may be a file path), without reading a URDF form's robot: that is
    :func:`graspopt.solver.kinematics.resolve.parse_spec`'s next step.

    Raises
    ------
    SpecError
        Naming every offending field.
    """
    return _validated(data, {"urdf_paths": True})  # a local caller may name URDF files


def validate_body(data: GraspSpec | dict[str, Any] | str | bytes) -> GraspSpec:
    """:func:`validate_spec` of input from elsewhere (a request body): ``robot.urdf`` may not
    name a file, only hold the URDF or name a shipped robot."""
    return _validated(data, None)


def _validated(data: GraspSpec | dict[str, Any] | str | bytes, context: dict[str, Any] | None) -> GraspSpec:
    if isinstance(data, GraspSpec):
        return data
    try:
        if isinstance(data, str | bytes):
            return GraspSpec.model_validate_json(data, context=context)
        return GraspSpec.model_validate(data, context=context)
    except ValidationError as exc:
        raise spec_error(exc) from None


def spec_error(exc: ValidationError) -> SpecError:
    """Our error for pydantic's, marking size-limit violations as oversized."""
    oversized = any(e["type"] == "too_long" and not _is_wrong_length(e) for e in exc.errors(include_url=False))
    return SpecError(spec_errors(exc), oversized=oversized)
