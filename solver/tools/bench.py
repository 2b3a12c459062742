"""The solve benchmark: the fast path against the straightforward alternative, side by side.

For the paper's examples and random grasps of 3 to 64 contacts, time in one run:

``fast``      ``solver.solve(spec)`` re-solving the same geometry with a new load
              each call (decomposition, program and Clarabel set-up reused);
``handle``    ``solver.compile(spec).solve(load=…)``: the compiled handle of a control loop;
``bare``      Clarabel alone, its set-up solver updated with the new data and solved:
              the floor of ``fast`` and ``handle``;
``cold``      the same with every cache cleared: the first solve of a new geometry;
``bare_cold`` Clarabel alone, set up from the assembled arrays and solved: the floor of ``cold``;
``cvxpy``     ``solver.solve`` with ``solver: cvxpy`` (decomposition reused, the
              reference formulation rebuilt per call);
``baseline``  the straightforward alternative: decompose, then write the same
              program in cvxpy and solve it, per call;
``osqp``, ``highs``  the linearised (8-facet pyramid) program through qpsolvers.

Reported: medians, each method's ratio to ``fast``, Clarabel's own solve time,
and whether ``fast`` and ``baseline`` agree. The methods are timed in turn, in
blocks, round after round (see :func:`_interleaved`), so that the machine's
noise falls on all of them alike: absolute times on shared machines are noisy;
the ratios are the result.
"""

from __future__ import annotations

import csv
import dataclasses
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import cache
from ..kinematics.matrices import grasp_matrices
from ..model.errors import GraspoptError
from ..model.examples import example
from ..model.spec import parse_spec
from ..optimisation.backends import clarabel_, cvxpy_
from ..optimisation.compiled import build
from ..optimisation.handle import compile as compile_grasp
from ..optimisation.problem import build_problem, load_displacement_of, parameters
from ..optimisation.solve import solve
from ..subspaces.decomposition import decompose

PAPER = ["paper-4.1", "paper-4.2", "paper-4.3", "paper-4.4"]
#: Shipped grasps whose displacements are bounded: the 4.4 finger within 0.1 rad, and the Allegro
#: fingertip grasp within its URDF limits, whose 16 joints are redundant (the program moves along
#: the fiber too).
BOUNDED = ["paper-4.4-small-motion", "allegro-fingertip"]
SIZES = [3, 8, 16, 32, 64]
METHODS = ["fast", "handle", "bare", "cold", "bare_cold", "cvxpy", "baseline", "osqp", "highs"]


def random_grasp(n_contacts: int, seed: int = 0) -> dict[str, Any]:
    """Fingers of three revolute joints around a sphere (r = 50 mm), soft and hard
    fingertip and phalanx contacts, some on the palm; the object's weight as load."""
    rng = np.random.default_rng(seed)
    n_fingers = max(1, n_contacts // 3)
    joints = []
    for f in range(n_fingers):
        axis = rng.normal(size=3)
        base = 0.09 * rng.normal(size=3) / 1.7
        for k in range(3):
            joints.append(
                {
                    "name": f"f{f}j{k}",
                    "axis": axis.tolist(),
                    "origin": (base * (1 - 0.25 * k)).tolist(),
                    "parent": f"f{f}j{k - 1}" if k else None,
                    "stiffness": 5.73,
                }
            )
    contacts = []
    for i in range(n_contacts):
        p = rng.normal(size=3)
        p *= 0.05 / np.linalg.norm(p)
        link = None if i % 5 == 4 else f"f{i % n_fingers}j{min(2, i // n_fingers)}"
        contacts.append(
            {
                "name": f"c{i}",
                "link": link,
                "position": p.tolist(),
                "normal": (-p / 0.05).tolist(),
                "model": "soft_finger" if i % 2 else "hard_finger",
                "friction": 0.6,
                "torsional_friction": 0.005,
                "compliance": {"linear": 5e-5, "angular": 0.17},
            }
        )
    return {
        "name": f"random-{n_contacts}",
        "joints": joints,
        "contacts": contacts,
        "load": {"force": [0.0, 0.0, -9.81]},
        "limits": {"normal_force": [0.0, 100.0]},
    }


def _clear_caches() -> None:
    cache.shared.clear()


def _cold(spec: dict[str, Any]) -> dict[str, Any]:
    """The first solve of a new geometry: nothing cached."""
    _clear_caches()
    return solve(spec)


def _baseline(spec: dict[str, Any]) -> float | None:
    """Decompose afresh, then state and solve the program in cvxpy."""
    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    return cvxpy_.solve(build_problem(s, d)).value


def _interleaved(runs: dict[str, Callable[[int], Any]], budget: float, max_rounds: int) -> dict[str, list[float]]:
    """Time the methods in turn, a block of calls each (~20 ms), round after round.

    Blocks keep each method in its steady state (as a planner calling it in a
    loop sees it), the rounds spread the machine's noise over every method alike.
    The first call of a block is not counted: it pays for the previous method's
    cold caches.
    """
    block = {}
    for method, fn in runs.items():
        fn(0)  # warm: imports, and the caches of the methods that keep them
        t = time.perf_counter()
        fn(0)
        block[method] = max(1, min(200, int(0.02 / max(time.perf_counter() - t, 1e-6))))
    times: dict[str, list[float]] = {m: [] for m in runs}
    start, k = time.perf_counter(), 0
    for _ in range(max_rounds):
        for method, fn in runs.items():
            for j in range(block[method] + (1 if block[method] > 1 else 0)):
                k += 1
                t = time.perf_counter()
                fn(k)
                if j or block[method] == 1:
                    times[method].append(time.perf_counter() - t)
        if min(len(v) for v in times.values()) >= 5 and time.perf_counter() - start > budget:
            break
    return times


def medians(runs: dict[str, Callable[[int], Any]], budget: float, max_rounds: int = 100) -> dict[str, float]:
    """Each method's median time per call [s], timed as :func:`_interleaved` does."""
    return {method: statistics.median(times) for method, times in _interleaved(runs, budget, max_rounds).items()}


def ms_table(
    rows: list[dict[str, Any]], methods: list[str], base: str, columns: list[tuple[str, str, int]]
) -> list[str]:
    """Rows of medians in ms with each one's ratio to ``base``; ``columns``: (key, heading, width) first."""
    head = " ".join(f"{title:<{w}}" if k == 0 else f"{title:>{w}}" for k, (_, title, w) in enumerate(columns))
    head += " " + " ".join(f"{m:>16}" for m in methods)
    out = [head, "-" * len(head)]
    for r in rows:
        lead = " ".join(f"{r[key]:<{w}}" if k == 0 else f"{r[key]:>{w}}" for k, (key, _, w) in enumerate(columns))
        out.append(lead + " " + " ".join(f"{f'{r[m] * 1e3:7.2f} ({r[m] / r[base]:5.1f}x)':>16}" for m in methods))
    return out


def uncached(fn: Callable[[], Any]) -> Callable[[int], Any]:
    """``fn`` as a method timed with every cache cleared first (what a new geometry pays)."""

    def run(_: int) -> Any:
        _clear_caches()
        return fn()

    return run


def _with_load(spec: dict[str, Any], k: int) -> dict[str, Any]:
    """The spec with the k-th load of a small deterministic sequence (a planner's new load)."""
    return spec | {"load": {"force": [0.3 * np.sin(k), 0.3 * np.cos(k), -9.81 - 0.1 * (k % 7)]}}


def _bare(spec: dict[str, Any]) -> tuple[Callable[[int], Any], Callable[[int], Any]]:
    """Clarabel alone on this grasp's program: ``(update + solve, set-up + solve)`` for the k-th load.

    What the fast path cannot beat: the persistent solver updated with the new
    data, and a solver set up from the already assembled arrays.
    """
    s = parse_spec(spec)
    c = build(s)
    d = c.decomposition
    loaded = [parse_spec(_with_load(spec, k)) for k in range(16)]
    data = [
        (*parameters(sk, d, "active"), load_displacement_of(d, "active", sk.wrench(), sk.current_forces))
        for sk in loaded
    ]
    program = c.clarabel.parametric.program

    def update(k: int) -> Any:
        return c.clarabel.solve(*data[k % 16])

    def setup(k: int) -> Any:
        q, b, _ = c.clarabel.parametric.data(*data[k % 16])
        return clarabel_.solve_program(dataclasses.replace(program, q=q, b=b))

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
        "handle": lambda k: handle.solve(load=loads[k % 16]),
        "bare": bare,
        "cold": lambda k: _cold(specs[k % 16]),
        "bare_cold": bare_cold,
        "cvxpy": lambda k: solve(by["cvxpy"][k % 16]),
        "baseline": lambda k: _baseline(specs[k % 16]),
        "osqp": lambda k: solve(by["osqp"][k % 16]),
        "highs": lambda k: solve(by["highs"][k % 16]),
    }
    row: dict[str, Any] = {"case": name, "contacts": len(spec["contacts"])}
    for method, times in _interleaved(runs, budget, max_rounds).items():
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
    return row


def run(sizes: list[int] = SIZES, out_dir: Path | None = None, budget: float = 2.0) -> list[dict[str, Any]]:
    """Run the benchmark; write CSV (and a plot, when matplotlib is there) to ``out_dir``."""
    cases = [(n, example(n)) for n in PAPER + BOUNDED] + [(f"random-{n}", random_grasp(n, seed=n)) for n in sizes]
    rows = [bench_case(name, spec, budget) for name, spec in cases]
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        write_csv(rows, out_dir / "solve.csv")
        plot(rows, out_dir / "solve.png")
    return rows


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def table(rows: list[dict[str, Any]]) -> str:
    """Medians in µs and the ratio of each method to ``fast``."""
    c = max(11, *(len(r["case"]) for r in rows))  # the case column's width
    head = f"{'case':<{c}} {'n':>3} {'e':>3} " + " ".join(f"{m:>14}" for m in METHODS)
    head += f" {'clarabel':>9} {'total/cl':>8} {'agree':>5}"
    out = [head, "-" * len(head)]
    for r in rows:
        cells = [f"{r[m] * 1e6:7.0f} ({r[m] / r['fast']:4.1f}x)" for m in METHODS]
        out.append(
            f"{r['case']:<{c}} {r['contacts']:>3} {r['e']:>3} "
            + " ".join(f"{c:>14}" for c in cells)
            + f" {r['clarabel_solve'] * 1e6:9.0f} {r['fast_total'] / r['clarabel_solve']:8.1f} {str(r['agree']):>5}"
        )
    out.append("times: median µs per solve (ratio to fast); clarabel: Clarabel's own solve time, µs;")
    out.append("total/cl: solve()'s own total time over Clarabel's solve time; agree: fast == baseline optimum")
    out.append("")
    out.append("against Clarabel alone on the same program (the floor):")
    out.append(f"{'case':<{c}} {'fast/bare':>10} {'handle/bare':>12} {'cold/bare_cold':>15} {'handle rate':>12}")
    for r in rows:
        out.append(
            f"{r['case']:<{c}} {r['fast'] / r['bare']:9.1f}x {r['handle'] / r['bare']:11.1f}x"
            f" {r['cold'] / r['bare_cold']:14.1f}x {1e-3 / r['handle']:9.1f} kHz"
        )
    return "\n".join(out)


class BenchFileError(GraspoptError):
    """A benchmark CSV that cannot be read."""


def read_csv(path: Path) -> list[dict[str, Any]]:
    """Rows written by :func:`write_csv`, numbers as numbers.

    Raises
    ------
    BenchFileError
        The file cannot be read or is not a benchmark CSV (one line, naming the file).
    """
    try:
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
        for r in rows:
            for k, v in r.items():
                if k not in ("case", "agree"):
                    r[k] = float(v)
    except OSError as exc:
        raise BenchFileError(f"{path}: {exc.strerror or exc} (run graspopt bench first)") from None
    except (ValueError, TypeError, csv.Error) as exc:
        raise BenchFileError(f"{path}: not a benchmark CSV written by graspopt bench ({exc})") from None
    if not rows:
        raise BenchFileError(f"{path}: no rows (run graspopt bench first)")
    return rows


def plot(rows: list[dict[str, Any]], path: Path) -> bool:
    """Time against the number of contacts, one line per method (False without matplotlib)."""
    try:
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
    for m in METHODS:
        ax.loglog(n, [r[m] * 1e3 for r in rnd], marker="o", label=m)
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
