"""Batch throughput: ``graspopt batch`` with 1 and 2 worker processes (and Ray), side by side.

A JSON Lines file of distinct random grasps (a new geometry every line, as a
dataset pipeline sees them) goes through the batch engine with 1 and then 2
workers, alternating, twice each; every run starts with a cold cache. The outputs
of every run are checked to agree line by line, in the same order. With ``ray``
the Ray engine on a local instance of 2 CPUs runs in the same rounds.

Reported: each engine's steady rate, timed from its ``SHORT``-th line written to its
last, and its start-up, the time to that line less the steady time of those lines.
Worker processes take ~0.6 s to start (a fork server that imports the solver), and
they pay their first solves' warm-up; a file of a thousand lines timed end to end
would mostly measure that, where a dataset of millions does not. Kept: the best
rate of the rounds and the longest start-up (the first round's starts the fork server).
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from graspopt import batch
from graspopt.solver import cache

from .grasps import random_grasp


def _strip(line: str) -> Any:
    """What must agree between runs: the whole line but its timings (every answer is an updated
    solver's, so a run that finds a geometry cached answers it to the bit as a cold one)."""

    def untimed(x: Any) -> Any:
        if isinstance(x, dict):
            return {k: untimed(v) for k, v in x.items() if not k.endswith("time_s")}
        return [untimed(v) for v in x] if isinstance(x, list) else x

    return untimed(json.loads(line))


#: Lines written before the steady clock starts (see the module docstring).
SHORT = 64


@dataclass(frozen=True)
class Rate:
    """One engine's steady rate [specs/s] and start-up [s]."""

    rate: float
    startup: float


def _timed(source: Path, out: Path, name: str, lines: int) -> Rate:
    cache.shared.clear()  # every run starts cold, as a new dataset does
    engine, workers = ("ray", 2) if name == "ray" else ("local", int(name))
    marks: dict[int, float] = {}

    def mark(n: int) -> None:
        if n in (SHORT, lines):
            marks[n] = time.perf_counter()

    start = time.perf_counter()
    batch.run(source, out, workers=workers, progress=False, engine=engine, on_line=mark)
    rate = (lines - SHORT) / max(marks[lines] - marks[SHORT], 1e-9)
    return Rate(rate, max(marks[SHORT] - start - SHORT / rate, 0.0))


def run(lines: int = 1000, contacts: int = 8, ray: bool = False) -> dict[str, Rate]:
    """Each engine's best steady rate and its start-up: ``{"1": …, "2": …[, "ray": …]}``."""
    if lines <= SHORT:
        raise ValueError(f"give more than {SHORT} lines")
    runs = ["1", "2", "ray"] if ray else ["1", "2"]
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "in.jsonl"
        source.write_text("".join(json.dumps(random_grasp(contacts, seed=k)) + "\n" for k in range(lines)))
        found: dict[str, list[Rate]] = {r: [] for r in runs}
        outputs: dict[str, list[Any]] = {}
        for name in runs * 2:
            out = Path(tmp) / f"out-{name}.jsonl"
            found[name].append(_timed(source, out, name, lines))
            outputs[name] = [_strip(x) for x in out.read_text().splitlines()]
        if any(outputs[r] != outputs["1"] for r in runs):
            raise AssertionError("the batch runs wrote different lines")
        # the best rate, and the longest start-up: the first round's pays for starting the fork server
        return {r: Rate(max(x.rate for x in v), max(x.startup for x in v)) for r, v in found.items()}


def summary(rates: dict[str, Rate], lines: int, contacts: int) -> str:
    """One sentence of :func:`run`'s rates."""
    one, two = rates["1"], rates["2"]
    said = f"1 worker {one.rate:.0f} specs/s, 2 workers {two.rate:.0f} specs/s ({two.rate / one.rate:.2f}x)"
    if "ray" in rates:
        said += f", ray (2 CPUs) {rates['ray'].rate:.0f} specs/s ({rates['ray'].rate / one.rate:.2f}x)"
    what = {"1": "1 worker", "2": "2 workers", "ray": "ray"}
    starts = ", ".join(f"{what[name]} {r.startup:.2f} s" for name, r in rates.items())
    return (
        f"batch of {lines} random {contacts}-contact grasps, steady rates: {said}; "
        f"start-up: {starts}; outputs agree line by line"
    )
