"""Timing the methods side by side: interleaved blocks, medians, ratios, and CSV files."""

from __future__ import annotations

import csv
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from graspopt.solver import cache
from graspopt.solver.model.errors import BenchFileError


def clear_caches() -> None:
    cache.shared.clear()


def interleaved(runs: dict[str, Callable[[int], Any]], budget: float, max_rounds: int) -> dict[str, list[float]]:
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
    return {method: statistics.median(times) for method, times in interleaved(runs, budget, max_rounds).items()}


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
        clear_caches()
        return fn()

    return run


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def read_csv(path: Path) -> list[dict[str, Any]]:
    """Rows written by :func:`write_csv`, numbers as numbers, ``True``/``False`` as booleans and an
    empty cell (a method that did not run: None) as None.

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
                if k != "case":
                    r[k] = _cell(v)
    except OSError as exc:
        raise BenchFileError(f"{path}: {exc.strerror or exc} (run graspopt bench first)") from None
    except (ValueError, TypeError, csv.Error) as exc:
        raise BenchFileError(f"{path}: not a benchmark CSV written by graspopt bench ({exc})") from None
    if not rows:
        raise BenchFileError(f"{path}: no rows (run graspopt bench first)")
    return rows


def _cell(text: str) -> float | bool | None:
    """One cell of :func:`write_csv`'s: csv writes None as an empty cell and a bool by its name."""
    named = {"": None, "True": True, "False": False}
    return named[text] if text in named else float(text)
