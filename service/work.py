"""What each request computes, as plain functions of its body bytes: ``Reply`` in, nothing raised.

They run either inline on the event loop (small specs only) or in a worker
process (:mod:`service.compute`), so they take bytes and return bytes: the
body is parsed, validated, computed and the answer serialised wherever the
work runs, and a worker that is killed for its budget takes nothing with it.

The body is read strictly (:func:`graspopt.solver.strict_json`). They call only graspopt.solver's
public names.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import orjson
from graspopt import solver
from graspopt.plots.grasp import FORMATS, plot_grasp
from graspopt.plots.scene import scene_json
from graspopt.service.statuses import entry_error, error_body, http_status
from graspopt.solver import GraspoptError, GraspSpec, Prepared, SpecError, design_preload, evaluate, strict_json
from pydantic import ValidationError


@dataclass(frozen=True)
class Reply:
    status: int
    content: bytes
    media_type: str = "application/json"


def error_reply(status: int, errors: list[tuple[str, str]]) -> Reply:
    return Reply(status, orjson.dumps(error_body(errors)))


def is_small(data: Any, max_contacts: int) -> bool:
    """A spec whose solve is provably short: the fast path on a handful of contacts, no URDF."""
    if not isinstance(data, dict):
        return True  # refused at once by validation
    contacts, joints, backend = data.get("contacts"), data.get("joints"), data.get("solver")
    return (
        data.get("robot") is None
        and (backend is None or backend == "clarabel")
        and (not isinstance(contacts, list) or len(contacts) <= max_contacts)
        and (not isinstance(joints, list) or len(joints) <= max_contacts)
    )


#: Force components of a spec this process computes (Settings.max_components; set per process).
max_components = 1024


def _spec(data: Any, computed: bool = True) -> GraspSpec:
    """The validated spec of a request body; one to be computed (not only drawn) is refused with
    413 past ``max_components``, before any work: it could not be answered within the budget."""
    return _parsed(data, computed).spec


def _parsed(data: Any, computed: bool = True) -> Prepared:
    """:func:`_spec` with its remembered validation: a geometry posted again (a new load, new
    forces) validates only its per-call fields, as ``solver.solve`` of a dict does. A body may not
    name a file (``files=False``)."""
    prepared = solver.prepare(data, files=False)
    spec = prepared.spec
    if computed and spec.l > max_components:
        said = (
            f"{spec.l} force components (contacts' sizes: 1 frictionless, 3 hard, 4 soft, 6 complete), over the "
            f"{max_components} this service computes (GRASPOPT_MAX_COMPONENTS)"
        )
        raise SpecError([("contacts", said)], oversized=True)
    return prepared


def _guarded(compute: Callable[[], Any], media_type: str = "application/json") -> Reply:
    """200 with what ``compute`` returns (bytes as they are, anything else as JSON), or the error's answer."""
    try:
        out = compute()
        return Reply(200, out if isinstance(out, bytes) else orjson.dumps(out), media_type)
    except (GraspoptError, ValidationError) as exc:
        return error_reply(*http_status(exc))


def solve(data: Any, bases: bool = False, frame: str = "world", gradients: bool = False) -> Reply:
    return _guarded(lambda: solver.solve(_parsed(data), bases=bases, frame=frame, gradients=gradients))


def analyse(data: Any) -> Reply:
    return _guarded(lambda: solver.analyse(_spec(data)))


def _entry(data: Any, bases: bool, frame: str) -> dict[str, Any]:
    try:
        return solver.solve(_parsed(data), bases=bases, frame=frame)
    except (GraspoptError, ValidationError) as exc:
        return entry_error(exc)


def share(items: list[Any], part: tuple[int, int] | None) -> list[Any]:
    """Share ``k`` of ``n`` of a batch's entries (contiguous, so that the shares join in order)."""
    if part is None:
        return items
    k, n = part
    return items[k * len(items) // n : (k + 1) * len(items) // n]


def _results(entries: list[dict[str, Any]], part: tuple[int, int] | None, max_bytes: int | None) -> Reply:
    """A batch's answer: ``{"results": [...]}``, or for a share its bare JSON array (joined by the caller)."""
    if part is not None:
        return Reply(200, orjson.dumps(entries))
    return results_reply(orjson.dumps({"results": entries}), max_bytes)


def results_reply(content: bytes, max_bytes: int | None) -> Reply:
    """A batch's whole answer ``content``, or 413 when it is larger than ``max_bytes``."""
    if max_bytes is not None and len(content) > max_bytes:
        reason = f"the results would take {len(content)} bytes, over the {max_bytes} answered at once"
        return error_reply(413, [("specs", reason)])
    return Reply(200, content)


def batch(
    data: Any,
    bases: bool,
    max_batch: int,
    max_bytes: int | None = None,
    part: tuple[int, int] | None = None,
    frame: str = "world",
) -> Reply:
    """Each spec on its own: a bad one gets its error entry and spoils nothing else (``part``: a share)."""
    if not isinstance(data, dict) or set(data) != {"specs"} or not isinstance(data["specs"], list):
        return error_reply(422, [("specs", 'give {"specs": [spec, ...]} and nothing else')])
    specs = data["specs"]
    if len(specs) > max_batch:
        return error_reply(413, [("specs", f"at most {max_batch} specs, got {len(specs)}")])
    return _results([_entry(s, bases, frame) for s in share(specs, part)], part, max_bytes)


def _evaluation(data: Any, keys: set[str], what: str) -> tuple[dict[str, Any], Any, bool]:
    """``(data, directions, min_friction)`` of an evaluate body; SpecError names the field."""
    if not isinstance(data, dict) or what not in data or not set(data) <= keys:
        others = ", ".join(f'"{k}"' for k in sorted(keys - {what}))
        raise SpecError([("body", f'give an object with "{what}" and optionally {others}')])
    min_friction = data.get("min_friction", False)
    if not isinstance(min_friction, bool):
        raise SpecError([("min_friction", "give true or false")])
    if "directions" in data and data["directions"] is None:  # leave it out for the axes
        raise SpecError([("directions", 'give "axes", {"sample": n, "seed": s} or a list of 6-vectors [N, N·m]')])
    return data, data.get("directions", "axes"), min_friction


def _enveloped(data: Any, query: dict[str, Any]) -> bool:
    """Whether a body is ``{"spec": …, options}`` (else it is the spec itself, as /v1/solve takes it,
    and its options come from the query); options in both places are refused, naming them."""
    if not isinstance(data, dict):
        raise SpecError([("body", 'give the spec (an object), or {"spec": …} with the options beside it')])
    enveloped = "spec" in data
    given = [k for k, v in query.items() if v is not None]
    if enveloped and given:
        raise SpecError([(given[0], 'give the options in the body beside "spec", or in the query with a bare spec')])
    return enveloped


def _query_json(text: str | None, field: str, default: Any) -> Any:
    """A query parameter that holds JSON (a list of wrenches, say); ``default`` when absent."""
    if text is None:
        return default
    try:
        return strict_json(text.encode())
    except SpecError:
        raise SpecError([(field, "give JSON text (a list, or an object)")]) from None


def _inner_spec(data: Any) -> GraspSpec:
    """A spec that is the ``spec`` field of a request body: its errors are named from the body."""
    try:
        return _spec(data)
    except (ValidationError, SpecError) as exc:
        status, errors = http_status(exc)
        raise SpecError([(f"spec.{f}" if f else "spec", m) for f, m in errors], oversized=status == 413) from None


def _evaluate_one(
    spec: Any, directions: Any, min_friction: bool, robust: Any = None, gradients: bool = False
) -> dict[str, Any]:
    return evaluate(_inner_spec(spec), directions=directions, min_friction=min_friction, robust=robust,
                    gradients=gradients)  # fmt: skip


def evaluate_one(
    data: Any, directions: str | None = None, min_friction: bool | None = None, gradients: bool = False
) -> Reply:
    """An evaluate body ``{"spec": …, "directions": …, "min_friction": …}``, or the bare spec with
    its options in the query (``directions``: "axes" or JSON text)."""

    def compute() -> dict[str, Any]:
        if _enveloped(data, {"directions": directions, "min_friction": min_friction}):
            body, given, friction = _evaluation(data, {"spec", "directions", "min_friction", "robust"}, "spec")
            return _evaluate_one(body["spec"], given, friction, body.get("robust"), gradients)
        given = "axes" if directions in (None, "axes") else _query_json(directions, "directions", "axes")
        return evaluate(_spec(data), directions=given, min_friction=bool(min_friction), gradients=gradients)

    return _guarded(compute)


def evaluate_batch(
    data: Any, max_batch: int, max_bytes: int | None = None, part: tuple[int, int] | None = None
) -> Reply:
    """Each candidate on its own, with the same directions: a bad one gets its error entry."""
    try:
        body, directions, min_friction = _evaluation(data, {"specs", "directions", "min_friction"}, "specs")
        if not isinstance(body["specs"], list):
            raise SpecError([("specs", "give a list of specs")])
        if len(body["specs"]) > max_batch:
            raise SpecError([("specs", f"at most {max_batch} specs, got {len(body['specs'])}")], oversized=True)
        solver.directions_of(directions, 1.0)  # the same for all: refuse it once, not per entry
    except SpecError as exc:
        return error_reply(*http_status(exc))

    def entry(spec: Any) -> dict[str, Any]:
        try:
            return _evaluate_one(spec, directions, min_friction)
        except (GraspoptError, ValidationError) as exc:
            return entry_error(exc)

    return _results([entry(s) for s in share(body["specs"], part)], part, max_bytes)


def design(data: Any, loads: str | None = None, objective: str | None = None, margin: float | None = None) -> Reply:
    """A design body ``{"spec": …, "loads": …, "objective": …, "margin": …}``, or the bare spec with
    its options in the query (``loads``: JSON text, required)."""

    def compute() -> dict[str, Any]:
        if not _enveloped(data, {"loads": loads, "objective": objective, "margin": margin}):
            if loads is None:
                raise SpecError(
                    [("loads", "required: give it in the query with a bare spec, or the body {spec, loads}")]
                )
            given = _query_json(loads, "loads", None)
            return design_preload(_spec(data), given, objective=objective or "max_margin", margin=margin)
        keys = {"spec", "loads", "objective", "margin"}
        if not {"spec", "loads"} <= set(data) or not set(data) <= keys:
            raise SpecError([("body", 'give an object with "spec" and "loads", and optionally "objective", "margin"')])
        spec = _inner_spec(data["spec"])
        return design_preload(
            spec, data["loads"], objective=data.get("objective", "max_margin"), margin=data.get("margin")
        )

    return _guarded(compute)


def scene(data: Any) -> Reply:
    return _guarded(lambda: scene_json(_spec(data, computed=False)))  # geometry only: no decomposition


def plot(data: Any, fmt: str, parts: bool = False) -> Reply:
    return _guarded(lambda: plot_grasp(_spec(data), fmt, parts=parts), FORMATS[fmt])


#: What a request computes: one of the functions above, of the parsed body and the route's options.
Work = Callable[..., Reply]


def from_body(compute: Work, body: bytes, **options: Any) -> Reply:
    """Parse a request's body and ``compute`` its answer (in a worker process, or inline)."""
    try:
        data = strict_json(body)
    except SpecError as exc:
        return error_reply(*http_status(exc))
    return compute(data, **options)
