"""Batch-file throughput: `graspopt batch` with 1 and 2 worker processes, side by side.

    .venv/bin/python benchmarks/bench_batch.py [--lines 600] [--contacts 8] [--ray]

Writes a JSON Lines file of distinct random grasps (a new geometry every line,
as a dataset pipeline sees them), runs the batch engine on it with 1 and then
2 workers (alternating, twice each), and reports specs/s and the ratio. With
``--ray`` the Ray engine on a local instance of 2 CPUs runs in the same rounds.
The outputs of every run are checked to agree line by line, in the same order.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from graspopt.solver import batchfile, cache
from graspopt.solver.bench import random_grasp


def _strip(line: str) -> tuple[str, float]:
    """What must agree between runs: the status and the margin (to the solver's accuracy, 1e-6 N: a run
    that finds a geometry in its cache updates a set-up solver instead of setting one up)."""
    out = json.loads(line)
    return out.get("status", "error"), round(out.get("margin") or 0.0, 6)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--lines", type=int, default=600)
    p.add_argument("--contacts", type=int, default=8)
    p.add_argument("--ray", action="store_true", help="also the Ray engine on a local 2-CPU instance")
    args = p.parse_args()
    runs = ["1", "2", "ray"] if args.ray else ["1", "2"]
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "in.jsonl"
        source.write_text("".join(json.dumps(random_grasp(args.contacts, seed=k)) + "\n" for k in range(args.lines)))
        rates: dict[str, list[float]] = {r: [] for r in runs}
        outputs: dict[str, list[tuple[str, float]]] = {}
        for run in runs * 2:
            out = Path(tmp) / f"out-{run}.jsonl"
            cache.shared.clear()  # every run starts cold, as a new dataset does
            engine, workers = ("ray", 2) if run == "ray" else ("local", int(run))
            start = time.perf_counter()  # the Ray engine's time includes starting and stopping its instance
            batchfile.run(source, out, workers=workers, progress=False, engine=engine)
            rates[run].append(args.lines / (time.perf_counter() - start))
            outputs[run] = [_strip(x) for x in out.read_text().splitlines()]
        assert all(outputs[r] == outputs["1"] for r in runs), "the runs wrote different lines"
        best = {r: max(v) for r, v in rates.items()}
        said = f"1 worker {best['1']:.0f} specs/s, 2 workers {best['2']:.0f} specs/s ({best['2'] / best['1']:.2f}x)"
        if args.ray:
            said += f", ray (2 CPUs) {best['ray']:.0f} specs/s ({best['ray'] / best['1']:.2f}x)"
        print(f"batch of {args.lines} random {args.contacts}-contact grasps: {said}; outputs agree line by line")


if __name__ == "__main__":
    main()
