"""JSON text read strictly: what a lenient parser would silently accept is refused, naming why.

Valid UTF-8; no NaN or Infinity; no duplicate keys (the last one would silently
win: a second ``load`` once changed a margin from 34.66 N to −569.5 N); at most
:data:`MAX_DEPTH` levels of nesting, checked without recursion. Parsing is
orjson's (fast); duplicate keys are found by the standard parser's hook.
"""

from __future__ import annotations

import json
from typing import Any

import orjson

from .errors import SpecError

#: Deepest nesting accepted (a spec is 5 levels deep; a batch 7).
MAX_DEPTH = 32


class _Duplicate(ValueError):
    pass


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise _Duplicate(k)
        out[k] = v
    return out


def _depth(value: Any) -> int:
    """Nesting depth, level by level without recursion (a hostile body must not recurse us); a
    scalar counts one level, as its container's child."""
    deepest, level = 1, [value] if type(value) in _CONTAINERS else []
    while level and deepest <= MAX_DEPTH:
        children = [x for v in level for x in (v.values() if type(v) is dict else v)]
        if children:
            deepest += 1
        level = [x for x in children if type(x) in _CONTAINERS]  # orjson's: exactly dict or list
    return deepest


_CONTAINERS = frozenset((dict, list))


class _Constant:
    """A ``NaN``, ``Infinity`` or ``-Infinity`` literal, as the standard parser found it."""

    def __init__(self, literal: str):
        self.literal = literal


def _path_of_constant(value: Any) -> tuple[str, str] | None:
    """``(path, literal)`` of the first :class:`_Constant` in document order (``load.force[2]``)."""
    stack: list[tuple[Any, str]] = [(value, "")]
    while stack:
        v, path = stack.pop()
        if isinstance(v, _Constant):
            return path, v.literal
        if isinstance(v, dict):
            stack += [(x, f"{path}.{k}" if path else str(k)) for k, x in reversed(v.items())]
        elif isinstance(v, list):
            stack += [(x, f"{path}[{i}]") for i, x in reversed(list(enumerate(v)))]
    return None


def _not_a_number(text: str, field: str, where: str) -> SpecError:
    """The error of a ``NaN`` or ``Infinity`` literal, naming its field (a planner's ``json.dumps``
    writes them when its own computation failed): ``load.force[2]: NaN is not a number``."""
    try:
        found = _path_of_constant(json.loads(text, parse_constant=_Constant))
    except ValueError:  # invalid elsewhere too: the position is all there is to say
        found = None
    if found is None:
        return SpecError([(field, f"not valid JSON: NaN and Infinity are not numbers in JSON ({where})")])
    path, literal = found
    at = path if field == "body" else f"{field}: {path}" if path else field
    return SpecError([(at or field, f"{literal} is not a number (JSON has no NaN or Infinity; {where})")])


def strict_json(body: bytes | str, field: str = "body") -> Any:
    """``body`` as JSON, refusing what a lenient parser would silently accept (errors on ``field``)."""
    try:
        text = body if isinstance(body, str) else body.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError([(field, f"not valid JSON: not UTF-8 text (byte {exc.start})")]) from None
    try:
        data = orjson.loads(text)  # fast, and bounded in depth by orjson itself (1024)
    except orjson.JSONDecodeError as exc:
        if "recursion" in str(exc).lower() or "depth limit" in str(exc).lower():
            raise SpecError([(field, f"not valid JSON: nested more than {MAX_DEPTH} levels deep")]) from None
        if text[exc.pos : exc.pos + 9].lstrip("-").startswith(("NaN", "Infinity")):
            raise _not_a_number(text, field, f"line {exc.lineno} column {exc.colno}") from None
        raise SpecError([(field, f"not valid JSON: {exc}")]) from None
    if _depth(data) > MAX_DEPTH:
        raise SpecError([(field, f"not valid JSON: nested more than {MAX_DEPTH} levels deep")])
    if isinstance(data, dict | list):  # only then can keys repeat; the standard parser sees them
        try:
            json.loads(text, object_pairs_hook=_unique_keys)
        except _Duplicate as dup:
            raise SpecError(
                [(field, f"duplicate key {dup.args[0]!r}: each key may appear once in an object")]
            ) from None
    return data


def whole(value: Any) -> int | None:
    """``value`` as an int where it is a whole number (JSON Schema's integer: 3 and 3.0 alike, a
    JSON text does not tell them apart by meaning); else None (booleans included)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return None
