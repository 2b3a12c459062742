"""Batch throughput: ``graspopt batch`` with 1 and 2 worker processes (and Ray), side by side.

A JSON Lines file of distinct random grasps (a new geometry every line, as a
dataset pipeline sees them) goes through the batch engine with 1 and then 2
workers, alternating, twice each; every run starts with a cold cache. Reported:
the best specs/s of each and their ratio. The outputs of every run are checked
to agree line by line, in the same order. With ``ray`` the Ray engine on a
local instance of 2 CPUs runs in the same rounds (its time includes starting
and stopping the instance).
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from .. import cache
from . import batchfile
from .bench import random_grasp


def _strip(line: str) -> tuple[str, float]:
    """What must agree between runs: the status and the margin (to the solver's accuracy, 1e-6 N: a run
    that finds a geometry in its cache updates a set-up solver instead of setting one up)."""
    out = json.loads(line)
    return out.get("status", "error"), round(out.get("margin") or 0.0, 6)


def run(lines: int = 400, contacts: int = 8, ray: bool = False) -> dict[str, float]:
    """Best specs/s per engine: ``{"1": …, "2": …[, "ray": …]}`` (see the module docstring)."""
    runs = ["1", "2", "ray"] if ray else ["1", "2"]
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "in.jsonl"
        source.write_text("".join(json.dumps(random_grasp(contacts, seed=k)) + "\n" for k in range(lines)))
        rates: dict[str, list[float]] = {r: [] for r in runs}
        outputs: dict[str, list[tuple[str, float]]] = {}
        for name in runs * 2:
            out = Path(tmp) / f"out-{name}.jsonl"
            cache.shared.clear()  # every run starts cold, as a new dataset does
            engine, workers = ("ray", 2) if name == "ray" else ("local", int(name))
            start = time.perf_counter()
            batchfile.run(source, out, workers=workers, progress=False, engine=engine)
            rates[name].append(lines / (time.perf_counter() - start))
            outputs[name] = [_strip(x) for x in out.read_text().splitlines()]
        if any(outputs[r] != outputs["1"] for r in runs):
            raise AssertionError("the batch runs wrote different lines")
        return {r: max(v) for r, v in rates.items()}


def summary(rates: dict[str, float], lines: int, contacts: int) -> str:
    """One sentence of :func:`run`'s rates."""
    said = f"1 worker {rates['1']:.0f} specs/s, 2 workers {rates['2']:.0f} specs/s ({rates['2'] / rates['1']:.2f}x)"
    if "ray" in rates:
        said += f", ray (2 CPUs) {rates['ray']:.0f} specs/s ({rates['ray'] / rates['1']:.2f}x)"
    return f"batch of {lines} random {contacts}-contact grasps: {said}; outputs agree line by line"
