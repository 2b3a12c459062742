"""Solve benchmark (the same as ``graspopt bench``): python benchmarks/bench_solve.py [sizes...]."""

from __future__ import annotations

import sys
from pathlib import Path

from graspopt.bench import solve as bench

if __name__ == "__main__":
    sizes = [int(a) for a in sys.argv[1:]] or bench.SIZES
    out = Path(__file__).parent / "results"
    rows = bench.run(sizes=sizes, out_dir=out)
    print(bench.table(rows))
    print(f"wrote {out / 'solve.csv'} and {out / 'solve.png'}")
