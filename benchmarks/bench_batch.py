"""Batch-file throughput: `graspopt batch` with 1 and 2 worker processes, side by side.

    .venv/bin/python benchmarks/bench_batch.py [--lines 600] [--contacts 8] [--ray]

The measurement is ``graspopt.bench.batch`` (also the batch line of
``graspopt bench``); this script runs it alone, with Ray if asked.
"""

from __future__ import annotations

import argparse

from graspopt.bench import batch as batch_bench


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--lines", type=int, default=600)
    p.add_argument("--contacts", type=int, default=8)
    p.add_argument("--ray", action="store_true", help="also the Ray engine on a local 2-CPU instance")
    args = p.parse_args()
    print(batch_bench.summary(batch_bench.run(args.lines, args.contacts, args.ray), args.lines, args.contacts))


if __name__ == "__main__":
    main()
