"""The paper's examples (docs/method.md, the paper's examples), shipped as JSON specs in SI units."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from .errors import UnknownExample

#: Examples malformed on purpose, to show what an error says: the CLI gives them; the REST
#: service, whose example answers are specs, does not.
MALFORMED = ("bad-normal",)


def example_names(well_formed: bool = False) -> list[str]:
    """Names of the shipped examples, sorted (``well_formed``: without :data:`MALFORMED`)."""
    files = resources.files("graspopt.solver.data").iterdir()
    names = sorted(f.name[: -len(".json")] for f in files if f.name.endswith(".json"))
    return [n for n in names if n not in MALFORMED] if well_formed else names


def example(name: str, well_formed: bool = False) -> dict[str, Any]:
    """The spec of a shipped example, as a dict (a fresh copy each call); ``well_formed``: only
    one that validates."""
    if well_formed and name in MALFORMED:
        raise UnknownExample(f"example {name!r} is malformed on purpose (to show an error): the CLI gives it")
    if name not in example_names(well_formed):
        raise UnknownExample(f"unknown example {name!r}; known: {', '.join(example_names(well_formed))}")
    text = resources.files("graspopt.solver.data").joinpath(f"{name}.json").read_text()
    return json.loads(text)
