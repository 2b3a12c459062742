"""Validation that remembers: a spec whose static part was validated before costs only its per-call fields.

A planner, a batch or a service re-solves one grasp with a new load many times.
Validating the whole spec on each call costs about a third of Clarabel's solve
on paper-4.4, nearly all of it for the geometry, which did not change. So the
spec's *static* part (every field but :data:`PER_CALL_FIELDS`) is keyed by its
pickle, which is exact about types and bits (``1`` and ``1.0``, NaN and null,
``0.0`` and ``-0.0`` all differ), and the validated spec is kept in the shared
cache. A call whose static part matches validates only its per-call fields,
with the spec's own field definitions and the checks that involve them. Any
error there falls back to the full validation, so errors read exactly as they
would have.

Not remembered: a spec whose ``robot.urdf`` names a file (the file may change
between calls), a static part of more than ``MAX_BYTES`` (its validation is
not what such a solve waits on) and anything pickle refuses.

The spec returned may share its static parts with the cached one: it is for a
solve's own use, and must not be changed (``solve`` never hands it out).
"""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError, create_model

from .. import cache
from .schema import KNOWN_SOLVERS, SHIPPED_ROBOT
from .spec import GraspSpec, validate_spec

#: Spec fields that vary between calls on the same grasp (a solve's load, forces and labels).
PER_CALL_FIELDS = ("name", "description", "load", "current_forces", "solver")

#: Static parts larger than this [bytes] (a URDF text inline) are validated afresh each time.
MAX_BYTES = 1 << 20

#: A validated spec holds about 13-14 times its pickle's bytes (tracemalloc, paper-4.4 and a
#: 16-contact grasp): what an entry counts against the shared cache's budget.
BYTES_PER_PICKLED = 16

#: What a "not remembered" entry (a URDF file's spec) counts [bytes]: its key and slot, so that
#: the budget bounds them too.
NOT_KEPT_BYTES = 256

# the per-call fields with GraspSpec's own definitions (types, bounds, strictness)
_PerCall = create_model(  # type: ignore[call-overload]
    "PerCall",
    __config__=GraspSpec.model_config,
    **{n: (GraspSpec.model_fields[n].annotation, GraspSpec.model_fields[n]) for n in PER_CALL_FIELDS},
)


@dataclass
class Known:
    """A validated spec and what solves have derived from its static part: cache keys by name, and
    the numeric grasp (:mod:`..kinematics.grasp`, made by the first solve; a call's own data are
    replaced in it)."""

    spec: GraspSpec
    size: int  # [bytes] it holds, estimated from its pickle
    l: int  # noqa: E741 - the spec's l (components of t), checked against current_forces on every call
    keys: dict[str, str] = field(default_factory=dict)
    grasp: Any = None


def parse(
    data: GraspSpec | dict[str, Any] | str | bytes,
    prepare: Callable[[GraspSpec], GraspSpec],
    validate: Callable[[Any], GraspSpec] = validate_spec,
) -> tuple[GraspSpec, Known | None]:
    """``validate`` (:func:`~graspopt.solver.model.spec.validate_spec`: as a local caller) then
    ``prepare`` (the caller's next step: reading a URDF form's robot), remembering dict specs by
    their static part, prepared. Each ``validate`` remembers its own: a service validates request
    bodies, which may not name files, with another.

    Returns the spec and its :class:`Known` entry (None when not remembered).

    Raises
    ------
    SpecError
        As :func:`~graspopt.solver.model.spec.validate_spec` and ``prepare``, naming every
        offending field.
    """

    def prepared(data: GraspSpec | dict[str, Any] | str | bytes) -> GraspSpec:
        return prepare(validate(data))

    if not isinstance(data, dict):
        return prepared(data), None
    static = {k: v for k, v in data.items() if k not in PER_CALL_FIELDS}
    try:
        blob = pickle.dumps(static, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - whatever pickle refuses is validated afresh
        return prepared(data), None
    if len(blob) > MAX_BYTES:
        return prepared(data), None
    tag = f"spec\0{validate.__module__}.{validate.__qualname__}\0".encode()
    key = hashlib.blake2b(tag + blob, digest_size=32).hexdigest()  # the cache's fixed key size
    fresh: list[GraspSpec] = []

    def remember() -> Known | None:
        fresh.append(prepared(data))  # raises for a bad spec: nothing is stored
        return Known(fresh[0], BYTES_PER_PICKLED * len(blob), fresh[0].l) if _static(fresh[0]) else None

    known = cache.shared.get(key, remember, lambda k: NOT_KEPT_BYTES if k is None else k.size)
    if fresh:  # validated just now, per-call fields included
        return fresh[0], known
    if known is None:  # a URDF file's spec: validated afresh each time
        return prepared(data), None
    spec = _with_call(known, data)
    return (spec, known) if spec is not None else (prepared(data), None)


def _static(spec: GraspSpec) -> bool:
    """Whether the spec's validation depends on its data alone (not on a file a URDF path names)."""
    if spec.robot is None:
        return True
    urdf = spec.robot.urdf
    return "<robot" in urdf or urdf.startswith(SHIPPED_ROBOT)


def _with_call(known: Known, data: dict[str, Any]) -> GraspSpec | None:
    """The remembered spec with the per-call fields of ``data``, validated; None where any of them is not valid."""
    try:
        given = _PerCall.model_validate({k: data[k] for k in PER_CALL_FIELDS if k in data})
    except ValidationError:
        return None
    if given.current_forces is not None and len(given.current_forces) != known.l:  # type: ignore[attr-defined]
        return None
    if given.solver not in KNOWN_SOLVERS:  # type: ignore[attr-defined]
        return None
    return known.spec.model_copy(update=given.__dict__)  # its fields, as a plain dict (dict(given) iterates them)
