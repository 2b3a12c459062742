"""What each request computes, as plain functions of its body bytes: ``Reply`` in, nothing raised.

They run either inline on the event loop (small specs only) or in a worker
process (:mod:`service.compute`), so they take bytes and return bytes: the
body is parsed, validated, computed and the answer serialised wherever the
work runs, and a worker that is killed for its budget takes nothing with it.

The body is read strictly: valid UTF-8 JSON, no duplicate keys (the last one
would silently win), at most :data:`MAX_DEPTH` levels of nesting.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import orjson
from graspopt import solver
from graspopt.solver.errors import GraspoptError, SolverError, SolverNotFound, SpecError
from graspopt.solver.examples import UnknownExample
from graspopt.solver.plot import FORMATS, plot_grasp
from graspopt.solver.spec import GraspSpec, spec_error
from pydantic import ValidationError

#: Deepest nesting of a body accepted (a spec is 5 levels deep; a batch 7).
MAX_DEPTH = 32


@dataclass(frozen=True)
class Reply:
    status: int
    content: bytes
    media_type: str = "application/json"


def error_reply(status: int, errors: list[tuple[str, str]]) -> Reply:
    return Reply(status, orjson.dumps(error_content(errors)))


def error_content(errors: list[tuple[str, str]]) -> dict[str, Any]:
    """The body of every 4xx/503 answer: ``{"message", "errors": [{"field", "message"}]}``."""
    return {
        "message": "; ".join(f"{f}: {m}" if f else m for f, m in errors),
        "errors": [{"field": f, "message": m} for f, m in errors],
    }


def failure(exc: Exception) -> tuple[int, list[tuple[str, str]]]:
    """The HTTP status and field errors of one of graspopt's exceptions."""
    if isinstance(exc, ValidationError):
        exc = spec_error(exc)
    if isinstance(exc, SpecError):
        return (413 if exc.oversized else 422), exc.errors
    if isinstance(exc, UnknownExample):
        return 404, [("name", str(exc))]
    if isinstance(exc, SolverNotFound):
        return 422, [("solver", str(exc))]
    if isinstance(exc, SolverError):
        return 422, [(exc.field, str(exc))]
    raise exc


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise SpecError([("body", f"duplicate key {k!r}: each key may appear once in an object")])
        out[k] = v
    return out


def _depth(value: Any) -> int:
    """Nesting depth, iteratively (a hostile body must not recurse us)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if d > MAX_DEPTH:
            break
        if isinstance(v, dict):
            stack += [(x, d + 1) for x in v.values()]
        elif isinstance(v, list):
            stack += [(x, d + 1) for x in v]
    return deepest


def strict_json(body: bytes) -> Any:
    """The body as JSON, refusing what a lenient parser would silently accept."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError([("body", f"not valid JSON: not UTF-8 text (byte {exc.start})")]) from None
    try:
        data = orjson.loads(text)  # fast, and bounded in depth by orjson itself (1024)
    except orjson.JSONDecodeError as exc:
        if "recursion" in str(exc).lower() or "depth limit" in str(exc).lower():
            raise SpecError([("body", f"not valid JSON: nested more than {MAX_DEPTH} levels deep")]) from None
        if text[exc.pos : exc.pos + 9].lstrip("-").startswith(("NaN", "Infinity")):
            where = f"line {exc.lineno} column {exc.colno}"
            raise SpecError([("body", f"not valid JSON: NaN and Infinity are not numbers in JSON ({where})")]) from None
        raise SpecError([("body", f"not valid JSON: {exc}")]) from None
    if _depth(data) > MAX_DEPTH:
        raise SpecError([("body", f"not valid JSON: nested more than {MAX_DEPTH} levels deep")])
    if isinstance(data, dict | list):  # only then can keys repeat; the standard parser sees them
        json.loads(text, object_pairs_hook=_unique_keys)
    return data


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


def _spec(data: Any) -> GraspSpec:
    # validated as a request body (no context): robot.urdf may not name server files
    return GraspSpec.model_validate(data)


def _guarded(compute: Any) -> Reply:
    try:
        return Reply(200, orjson.dumps(compute()))
    except (GraspoptError, ValidationError) as exc:
        return error_reply(*failure(exc))


def solve(data: Any, bases: bool = False) -> Reply:
    return _guarded(lambda: solver.solve(_spec(data), bases=bases))


def analyse(data: Any) -> Reply:
    return _guarded(lambda: solver.analyse(_spec(data)))


def _entry(data: Any, bases: bool) -> dict[str, Any]:
    try:
        return solver.solve(_spec(data), bases=bases)
    except (GraspoptError, ValidationError) as exc:
        status, errors = failure(exc)
        return {"status_code": status, "error": error_content(errors)}


def batch(data: Any, bases: bool, max_batch: int, max_bytes: int) -> Reply:
    """Each spec on its own: a bad one gets its error entry and spoils nothing else."""
    if not isinstance(data, dict) or set(data) != {"specs"} or not isinstance(data["specs"], list):
        return error_reply(422, [("specs", 'give {"specs": [spec, ...]} and nothing else')])
    specs = data["specs"]
    if len(specs) > max_batch:
        return error_reply(413, [("specs", f"at most {max_batch} specs, got {len(specs)}")])
    content = orjson.dumps({"results": [_entry(s, bases) for s in specs]})
    if len(content) > max_bytes:
        return error_reply(
            413, [("specs", f"the results would take {len(content)} bytes, over the {max_bytes} answered at once")]
        )
    return Reply(200, content)


def plot(data: Any, fmt: str) -> Reply:
    try:
        return Reply(200, plot_grasp(_spec(data), fmt), FORMATS[fmt])
    except (GraspoptError, ValidationError) as exc:
        return error_reply(*failure(exc))


def from_body(kind: str, body: bytes, **options: Any) -> Reply:
    """Parse and compute a request of ``kind`` (``solve``, ``analyse``, ``batch``, ``plot``)."""
    try:
        data = strict_json(body)
    except SpecError as exc:
        return error_reply(*failure(exc))
    return KINDS[kind](data, **options)


KINDS: dict[str, Callable[..., Reply]] = {"solve": solve, "analyse": analyse, "batch": batch, "plot": plot}
