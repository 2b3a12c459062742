"""Batch-file throughput: `graspopt batch` with 1 and 2 worker processes, side by side.

    .venv/bin/python benchmarks/bench_batch.py [--lines 600] [--contacts 8]

Writes a JSON Lines file of distinct random grasps (a new geometry every line,
as a dataset pipeline sees them), runs the batch engine on it with 1 and then
2 workers (alternating, twice each), and reports specs/s and the ratio. The
outputs of both runs are checked to agree line by line, in the same order.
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
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / "in.jsonl"
        source.write_text("".join(json.dumps(random_grasp(args.contacts, seed=k)) + "\n" for k in range(args.lines)))
        rates: dict[int, list[float]] = {1: [], 2: []}
        outputs: dict[int, list[tuple[str, float]]] = {}
        for workers in (1, 2, 1, 2):
            out = Path(tmp) / f"out-{workers}.jsonl"
            cache.shared.clear()  # every run starts cold, as a new dataset does
            start = time.perf_counter()
            batchfile.run(source, out, workers=workers, progress=False)
            rates[workers].append(args.lines / (time.perf_counter() - start))
            outputs[workers] = [_strip(x) for x in out.read_text().splitlines()]
        assert outputs[1] == outputs[2], "the two runs wrote different lines"
        best = {w: max(r) for w, r in rates.items()}
        print(
            f"batch of {args.lines} random {args.contacts}-contact grasps: 1 worker {best[1]:.0f} specs/s, "
            f"2 workers {best[2]:.0f} specs/s ({best[2] / best[1]:.2f}x); outputs agree line by line"
        )


if __name__ == "__main__":
    main()
