"""The paper's examples (docs/method.md, the paper's examples), shipped as JSON specs in SI units."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from .errors import UnknownExample


def example_names() -> list[str]:
    """Names of the shipped examples, sorted."""
    files = resources.files("graspopt.solver.data").iterdir()
    return sorted(f.name[: -len(".json")] for f in files if f.name.endswith(".json"))


def example(name: str) -> dict[str, Any]:
    """The spec of a shipped example, as a dict (a fresh copy each call)."""
    if name not in example_names():
        raise UnknownExample(f"unknown example {name!r}; known: {', '.join(example_names())}")
    text = resources.files("graspopt.solver.data").joinpath(f"{name}.json").read_text()
    return json.loads(text)
