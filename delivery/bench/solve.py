"""The solve benchmark: the fast path against the straightforward alternative, side by side.

For the paper's examples, the Allegro power grasp and random grasps of 3 to 64 contacts, time in one run:

``fast``      ``solver.solve(spec)`` re-solving the same geometry with a new load
              each call (decomposition, program and Clarabel set-up reused);
``gradients`` the same with ``gradients=True``: the objective's derivative added;
``handle``    ``solver.compile(spec).solve(load=…)``: the compiled handle of a control loop;
``arrays``    ``solver.compile(spec).solve_arrays(load)``: the same, arrays and no dicts;
``bare``      Clarabel alone, its set-up solver updated with the new ``q`` and ``b`` (made
              beforehand) and solved: the floor of ``fast`` and ``handle``;
``cold``      the same with every cache cleared: the first solve of a new geometry;
``bare_cold`` Clarabel alone, set up from the matrices in its own form (made beforehand) and
              solved: the floor of ``cold``;
``floor``     Clarabel alone, updated with ``q`` and ``b`` and solved, on the program stated by hand
              from the definitions (:func:`.pipeline.program`), where the pipeline states it: so that
              ``bare``, graspopt's own program, is measured against the smallest one too;
``floor_cold`` the same program, set up (Clarabel's default settings) and solved;
``pipeline``  the straightforward numpy/scipy pipeline of a new geometry, from the definitions
              (:mod:`.pipeline`: G, J, K, the SVD decomposition, the same program, Clarabel
              set-up and solve), where it states the spec's program: what ``cold`` replaces;
``cvxpy``     ``solver.solve`` with ``solver: cvxpy`` (decomposition reused, the
              reference formulation rebuilt per call);
``baseline``  the straightforward alternative: decompose, then write the same
              program in cvxpy and solve it, per call;
``osqp``, ``highs``  the linearised (8-facet pyramid) program through qpsolvers;
``export``    ``graspopt export``'s C library, timed in C by its bench (the median of five turns of
              2,000 calls on loads around the spec's), where it exports (up to
              ``EXPORT_MAX_CONTACTS`` contacts: beyond, the generated C takes long to compile);
              another process, so not in the interleaved rounds: each turn is followed by 200 of
              ``bare``'s calls, and ``export/bare`` is over those (``bare_export``).

Reported: medians, each method's ratio to ``fast``, Clarabel's own solve time,
and whether ``fast`` agrees with ``baseline`` and with ``pipeline``. The methods are timed in turn, in
blocks, round after round (see :func:`graspopt.bench.timing.interleaved`), so that the machine's
noise falls on all of them alike: absolute times on shared machines are noisy;
the ratios are the result.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import clarabel
import numpy as np
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.kinematics.matrices import grasp_matrices
from graspopt.solver.kinematics.resolve import parse_spec
from graspopt.solver.model.examples import example
from graspopt.solver.optimisation.backends import clarabel_, cvxpy_
from graspopt.solver.optimisation.statement import statement_of
from graspopt.solver.results.compiled import build
from graspopt.solver.results.handle import compile as compile_grasp
from graspopt.solver.results.solve import solve
from graspopt.solver.subspaces.decomposition import decompose

from . import pipeline
from .grasps import random_grasp
from .timing import clear_caches, interleaved, write_csv

PAPER = ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4"]
#: Shipped grasps whose displacements are bounded: the 4.4 finger within 0.1 rad, and the Allegro
#: fingertip grasp within its URDF limits, whose 16 joints are redundant (the program moves along
#: the fiber too).
BOUNDED = ["paper-4.4-small-motion", "allegro-fingertip"]
#: A hand's whole-limb grasp: ten contacts on inner links, fingertips and the palm (the export's goal).
HANDS = ["allegro-power"]
SIZES = [3, 8, 16, 32, 64]
METHODS = ["fast", "gradients", "handle", "arrays", "bare", "floor", "cold", "bare_cold", "floor_cold", "pipeline",
           "cvxpy", "baseline"]  # fmt: skip
METHODS += ["osqp", "highs"]


def _cold(spec: dict[str, Any]) -> dict[str, Any]:
    """The first solve of a new geometry: nothing cached."""
    clear_caches()
    return solve(spec)


def _baseline(spec: dict[str, Any]) -> float | None:
    """Decompose afresh, then state and solve the program in cvxpy."""
    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    return cvxpy_.solve(statement_of(grasp_of(s), d)).value


def _with_load(spec: dict[str, Any], k: int) -> dict[str, Any]:
    """The spec with the k-th load of a small deterministic sequence (a planner's new load)."""
    return spec | {"load": {"force": [0.3 * np.sin(k), 0.3 * np.cos(k), -9.81 - 0.1 * (k % 7)]}}


def _bare(spec: dict[str, Any]) -> tuple[Callable[[int], Any], Callable[[int], Any]]:
    """Clarabel alone on this grasp's program: ``(update + solve, set-up + solve)`` for the k-th load.

    What the fast path cannot beat, with none of graspopt's Python in the timed call: each
    load's ``q`` and ``b``, and the program's matrices in Clarabel's form, are made beforehand;
    timed are Clarabel's own ``update`` and ``solve`` of one set-up solver, and its constructor
    and ``solve``.
    """
    s = parse_spec(spec)
    c = build(grasp_of(s))
    loaded = [parse_spec(_with_load(spec, k)) for k in range(16)]
    parametric = c.clarabel.parametric
    program = parametric.program
    per_load = []
    for sk in loaded:
        g = grasp_of(sk)
        q, b, _ = parametric.data_at(c.theta(g.load, g.current_forces))
        per_load.append(clarabel_.clarabel_data(dataclasses.replace(program, q=q, b=b)))
    return _clarabel_alone(per_load, clarabel_.settings(False))


def _floor(specs: list[dict[str, Any]]) -> tuple[Callable[[int], Any], Callable[[int], Any]]:
    """Clarabel alone on the program stated by hand: ``(update + solve, set-up + solve)``, its data
    for each load made beforehand (the persistent solver with presolve off, as updates need)."""
    per_load = [pipeline.program(s) for s in specs]
    plain = clarabel.DefaultSettings()
    plain.verbose = False
    return _clarabel_alone(per_load, plain)


def _clarabel_alone(per_load: list[Any], cold: Any) -> tuple[Callable[[int], Any], Callable[[int], Any]]:
    """``(update + solve, set-up + solve)`` of Clarabel alone on each load's ready data: one
    persistent solver (presolve off, as updates need), and a constructor with ``cold`` settings."""
    persistent = clarabel.DefaultSolver(*per_load[0], clarabel_.settings(True))

    def update(k: int) -> Any:
        _, q, _, b, _ = per_load[k % 16]
        persistent.update(q=q, b=b)
        return persistent.solve()

    def setup(k: int) -> Any:
        return clarabel.DefaultSolver(*per_load[k % 16], cold).solve()

    return update, setup


def bench_case(name: str, spec: dict[str, Any], budget: float = 2.0, max_rounds: int = 200) -> dict[str, Any]:
    """Time every method on one grasp; return a row of medians [s] and checks."""
    pyramid = spec | {"friction_model": {"kind": "pyramid", "facets": 8}}
    handle = compile_grasp(spec)
    # every method gets its k-th input ready-made (as bare and handle always did): timed is the call alone
    specs = [_with_load(spec, k) for k in range(16)]
    loads = [[*s["load"]["force"], 0.0, 0.0, 0.0] for s in specs]
    pyramids = [_with_load(pyramid, k) for k in range(16)]
    by = {"cvxpy": [s | {"solver": "cvxpy"} for s in specs]}
    by |= {name: [p | {"solver": name} for p in pyramids] for name in ("osqp", "highs")}
    bare, bare_cold = _bare(spec)
    runs: dict[str, Callable[[int], Any]] = {
        "fast": lambda k: solve(specs[k % 16]),
        "gradients": lambda k: solve(specs[k % 16], gradients=True),
        "handle": lambda k: handle.solve(load=loads[k % 16]),
        "arrays": lambda k: handle.solve_arrays(loads[k % 16]),
        "bare": bare,
        "cold": lambda k: _cold(specs[k % 16]),
        "bare_cold": bare_cold,
        "pipeline": lambda k: pipeline.margin(specs[k % 16]),
        "cvxpy": lambda k: solve(by["cvxpy"][k % 16]),
        "baseline": lambda k: _baseline(specs[k % 16]),
        "osqp": lambda k: solve(by["osqp"][k % 16]),
        "highs": lambda k: solve(by["highs"][k % 16]),
    }
    if pipeline.covered(spec):
        runs["floor"], runs["floor_cold"] = _floor(specs)
    else:
        del runs["pipeline"]
    row: dict[str, Any] = {"case": name, "contacts": len(spec["contacts"]), "pipeline": None, "floor": None,
                           "floor_cold": None}  # fmt: skip
    for method, times in interleaved(runs, budget, max_rounds).items():
        row[method] = statistics.median(times)
    fast = [solve(_with_load(spec, k)) for k in range(1, 21)]
    row["clarabel_solve"] = statistics.median(r["solver"]["solve_time_s"] for r in fast)
    row["fast_total"] = statistics.median(r["solver"]["total_time_s"] for r in fast)
    row["e"] = fast[0]["analysis"]["e"]
    same = [
        abs((r["objective"]["value"] or 0.0) - (_baseline(_with_load(spec, k)) or 0.0))
        <= 1e-4 * (1 + abs(r["objective"]["value"] or 0.0))
        for k, r in zip(range(1, 4), fast, strict=False)
    ]
    row["agree"] = all(same)
    row["pipeline_agree"] = _pipeline_agrees(spec, fast[:3]) if "pipeline" in runs else None
    row["export"], row["bare_export"] = _exported(spec, bare)
    return row


def _pipeline_agrees(spec: dict[str, Any], fast: list[dict[str, Any]]) -> bool:
    """The pipeline's margin equals fast's on the loads 1, 2, 3 (to 1e-4 of it, and of 1 N)."""
    margins = [pipeline.margin(_with_load(spec, k)) for k in range(1, len(fast) + 1)]
    return all(
        m is not None and abs(r["objective"]["value"] - m) <= 1e-4 * (1 + abs(m))
        for m, r in zip(margins, fast, strict=True)
    )


#: Contacts of the largest grasp the export column builds: QOCOGEN unrolls the program's LDL
#: factorisation into straight-line C, and random-32's (4 MB of ldl.c) kept gcc -O3 busy for over
#: ten minutes and 2 GB; random-16's compiles in seconds.
EXPORT_MAX_CONTACTS = 16


#: Turns of the export's C bench and Clarabel's bare solve, one after the other: the C bench is
#: another process, so it cannot join the interleaved rounds; turns put both on the machine alike.
EXPORT_TURNS = 5


def _exported(spec: dict[str, Any], bare: Callable[[int], Any]) -> tuple[float | None, float | None]:
    """``(export, bare)``: the exported C library's median solve [s], timed by its own bench, and
    Clarabel's bare update + solve, timed in turns with it; ``(None, None)`` where the grasp does
    not export, is larger than ``EXPORT_MAX_CONTACTS``, or the export extra or a C compiler is
    missing."""
    if len(spec["contacts"]) > EXPORT_MAX_CONTACTS:
        return None, None
    import json
    import subprocess
    import tempfile

    from graspopt.solver.model.errors import GraspoptError

    try:
        from graspopt.solver.embedded.export import compile_bench, export

        with tempfile.TemporaryDirectory() as folder:
            exe = compile_bench(export(spec, folder, "bench"))
            exported, floor = [], []
            for turn in range(EXPORT_TURNS):
                done = subprocess.run([str(exe), "2000"], capture_output=True, text=True, check=True, timeout=600)
                exported.append(float(json.loads(done.stdout)["median_s"]))
                floor.append(statistics.median(_timed(bare, 1000 * turn, 200)))
            return statistics.median(exported), statistics.median(floor)
    except (GraspoptError, subprocess.CalledProcessError, OSError):
        return None, None


def _timed(fn: Callable[[int], Any], start: int, calls: int) -> list[float]:
    """Each of ``calls`` calls' time [s], the k-th load from ``start`` on."""
    times = []
    for k in range(start, start + calls):
        t = time.perf_counter()
        fn(k)
        times.append(time.perf_counter() - t)
    return times


def run(sizes: list[int] = SIZES, out_dir: Path | None = None, budget: float = 2.0) -> list[dict[str, Any]]:
    """Run the benchmark; write CSV (and a plot, when matplotlib is there) to ``out_dir``."""
    cases = [(n, example(n)) for n in PAPER + BOUNDED + HANDS] + [
        (f"random-{n}", random_grasp(n, seed=n)) for n in sizes
    ]
    rows = [bench_case(name, spec, budget) for name, spec in cases]
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_csv(rows, out_dir / "solve.csv")
        plot(rows, out_dir / "solve.png")
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """Medians in µs and the ratio of each method to ``fast``."""
    c = max(11, *(len(r["case"]) for r in rows))  # the case column's width
    head = f"{'case':<{c}} {'n':>3} {'e':>3} " + " ".join(f"{m:>14}" for m in METHODS)
    head += f" {'clarabel':>9} {'total/cl':>8} {'agree':>5}"
    out = [head, "-" * len(head)]
    for r in rows:
        cells = ["-" if r[m] is None else f"{r[m] * 1e6:7.0f} ({r[m] / r['fast']:4.1f}x)" for m in METHODS]
        out.append(
            f"{r['case']:<{c}} {r['contacts']:>3} {r['e']:>3} "
            + " ".join(f"{c:>14}" for c in cells)
            + f" {r['clarabel_solve'] * 1e6:9.0f} {r['fast_total'] / r['clarabel_solve']:8.1f} {_agree(r):>5}"
        )
    out.append("times: median µs per solve (ratio to fast); clarabel: Clarabel's own solve time, µs;")
    out.append("total/cl: solve()'s own total time over Clarabel's solve time; agree: fast == baseline optimum,")
    out.append("and == pipeline's where it runs ('-': not stated by the pipeline)")
    out.append("")
    out.append("against Clarabel alone on the same program (the floor):")
    ratios = (("fast/bare", 10), ("handle/bare", 12), ("arrays/bare", 12), ("export/bare", 12),
              ("cold/bare_cold", 15), ("cold/pipeline", 14))  # fmt: skip
    out.append(f"{'case':<{c}} " + " ".join(f"{name:>{width}}" for name, width in ratios) + f" {'handle rate':>12}")
    for r in rows:
        export = "-" if r.get("export") is None else f"{r['export'] / r['bare_export']:.2f}x"
        cold = "-" if r.get("pipeline") is None else f"{r['cold'] / r['pipeline']:.2f}x"
        out.append(
            f"{r['case']:<{c}} {r['fast'] / r['bare']:9.2f}x {r['handle'] / r['bare']:11.2f}x"
            f" {r['arrays'] / r['bare']:11.2f}x {export:>12} {r['cold'] / r['bare_cold']:14.1f}x {cold:>14}"
            f" {1e-3 / r['handle']:9.1f} kHz"
        )
    floored = [r for r in rows if r.get("floor") is not None]
    if floored:
        out.append("")
        out.append("against Clarabel alone on the program stated by hand (the smallest; where the pipeline states it):")
        names = ("bare/floor", "handle/floor", "arrays/floor", "bare_cold/floor_cold")
        out.append(f"{'case':<{c}} " + " ".join(f"{name:>20}" for name in names))
        for r in floored:
            out.append(f"{r['case']:<{c}} " + " ".join(f"{r[a] / r[b]:19.2f}x" for a, b in
                                                        (n.split("/") for n in names)))  # fmt: skip
    return "\n".join(out)


def _agree(r: dict[str, Any]) -> str:
    """``agree``: True when fast meets baseline and, where it ran, the pipeline."""
    return str(r["agree"] and r.get("pipeline_agree") is not False)


def plot(rows: list[dict[str, Any]], path: Path) -> bool:
    """Time against the number of contacts, one line per method (False without matplotlib)."""
    try:
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.ticker import NullFormatter
    except ImportError:
        return False
    rnd = [r for r in rows if str(r["case"]).startswith("random")]
    fig = Figure(figsize=(7.4, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    n = [r["contacts"] for r in rnd]
    tab20 = matplotlib.colormaps["tab20"]  # a colour apiece: the default cycle has ten
    colours = [tab20(k / 20) for k in (*range(0, 20, 2), *range(1, 20, 2))]
    for m, colour in zip(METHODS, colours, strict=False):
        if all(r[m] is not None for r in rnd):
            ax.loglog(n, [r[m] * 1e3 for r in rnd], marker="o", label=m, color=colour)
    ax.loglog(n, [r["clarabel_solve"] * 1e3 for r in rnd], "k--", label="Clarabel's solve")
    ax.set_xticks(n, [str(int(k)) for k in n])  # the sizes measured, as plain numbers
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("contacts")
    ax.set_ylabel("time per solve [ms]")
    ax.set_title("graspopt solve: median time per call")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return True
