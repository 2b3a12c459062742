"""JSON Lines batches: one spec a line in, one result (or error object) a line out, in order.

    graspopt batch IN.jsonl -o OUT.jsonl [--workers N] [--resume] [--task solve|evaluate] [--engine local|ray]

* An error line is ``{"line": n, "status_code": 422, "error": {"message", "errors"}}``
  (``n`` counts from 1; ``status_code`` is what the service would answer).
* Memory stays flat however long the file: lines are read as they are needed
  and at most ``window`` of them are in flight (a semaphore holds the reader).
* Worker processes (``multiprocessing``, forkserver) solve in parallel; results are
  written in input order as soon as they are in, one whole line per write.
* ``--resume`` counts the complete lines already in OUT (a cut-off last line is
  dropped), skips as many input lines and appends the rest, so an interrupted
  run (Ctrl-C, a killed job) neither redoes nor loses a line.
* A progress bar with rate and ETA (tqdm) is shown when stderr is a terminal.
* ``--task evaluate`` evaluates each spec (:func:`solver.quality.evaluate`) instead of solving it.
* ``--engine ray`` runs the same lines as Ray tasks over chunks, on a local Ray instance or an
  existing cluster (:mod:`solver.tools.batch_ray`); output, order, errors and resume are the same.
"""

from __future__ import annotations

import functools
import json
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..kernels import hold_blas_to_one_thread
from ..model.errors import GraspoptError, SpecError, error_body, status_of
from ..model.jsontext import strict_json
from ..model.spec import GraspSpec
from ..optimisation.solve import solve

#: Lines in flight at most, per worker; lines sent to a worker at a time.
WINDOW_PER_WORKER = 64
CHUNK = 16


def _dump(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


@dataclass(frozen=True)
class Task:
    """What each line's spec gets: ``solve``, or ``evaluate`` with these directions (picklable)."""

    kind: str = "solve"
    directions: Any = "axes"
    min_friction: bool = False

    def __call__(self, spec: GraspSpec | dict[str, Any]) -> dict[str, Any]:
        if self.kind == "evaluate":
            from ..quality import evaluate

            return evaluate(spec, directions=self.directions, min_friction=self.min_friction)
        return solve(spec)


SOLVE = Task()


def solve_line(item: tuple[int, str], task: Task = SOLVE) -> str:
    """One input line → one output line (without its newline); never raises for the line's fault."""
    number, text = item
    try:
        if not text.strip():
            raise SpecError([("spec", "empty line: give one spec per line")])
        # the line's object as it is: solve() remembers what it validated, so a file that sweeps one
        # grasp through many loads validates its geometry once (a new geometry costs the same)
        return _dump(task(_parsed(number, text)))
    except GraspoptError as exc:
        status, errors = status_of(exc)
        return _dump({"line": number, "status_code": status, "error": error_body(errors)})
    except Exception as exc:  # noqa: BLE001 - a bug of ours on one line must not lose the others
        return _dump({"line": number, "status_code": 500, "error": error_body([("", f"internal error: {exc!r}")])})


def _parsed(number: int, text: str) -> Any:
    """The line's JSON; a line that is not UTF-8 (read with surrogate escapes) says so by number."""
    try:
        return strict_json(text, field="spec")
    except SpecError:
        try:
            text.encode("utf-8")
        except UnicodeEncodeError:
            raise SpecError([("spec", f"line {number} is not UTF-8 text")]) from None
        raise


def solve_chunk(chunk: list[tuple[int, str]], task: Task = SOLVE) -> list[str]:
    """Lines in, lines out, in order (the unit of work of a worker or a Ray task)."""
    hold_blas_to_one_thread()  # a Ray worker runs many tasks: this sets it once
    return [solve_line(item, task) for item in chunk]


def count_lines(path: Path) -> int:
    """Newline-terminated lines, plus a last one without its newline (read in 1 MiB blocks)."""
    n, last = 0, b"\n"
    with path.open("rb") as f:
        while block := f.read(2**20):
            n += block.count(b"\n")
            last = block[-1:]
    return n + (last != b"\n")


def complete_lines(out: Path) -> int:
    """Complete lines of an earlier run's output; a cut-off last line is removed from the file."""
    if not out.exists():
        return 0
    data_end, n = 0, 0
    with out.open("rb") as f:
        offset = 0
        while block := f.read(2**20):
            n += block.count(b"\n")
            k = block.rfind(b"\n")
            if k >= 0:
                data_end = offset + k + 1
            offset += len(block)
    os.truncate(out, data_end)
    return n


def _lines(path: Path, skip: int) -> Iterator[tuple[int, str]]:
    with path.open(encoding="utf-8", errors="surrogateescape") as f:
        for number, line in enumerate(f, 1):
            if number > skip:
                yield number, line.rstrip("\n")


def _quiet_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    hold_blas_to_one_thread()  # workers share the cores: BLAS threads would only contend


@dataclass
class Outcome:
    written: int
    skipped: int
    interrupted: bool


def run(
    source: Path,
    out: Path,
    workers: int = 1,
    resume: bool = False,
    progress: bool | None = None,
    task: Task = SOLVE,
    engine: str = "local",
    address: str | None = None,
    on_line: Callable[[int], None] | None = None,
) -> Outcome:
    """Solve (or evaluate) every line of ``source`` into ``out`` (see the module docstring);
    ``on_line(n)`` is called after the n-th line of this run is written (the benchmark's clock)."""
    skipped = complete_lines(out) if resume else 0
    items = _lines(source, skipped)
    if engine == "ray":
        from . import batch_ray

        lines = batch_ray.results(items, workers, address, task)
    else:
        lines = _results(items, workers, task)
    written = 0
    bar = _progress(source, skipped, sys.stderr.isatty() if progress is None else progress)
    with out.open("a" if resume else "w", encoding="utf-8") as sink:
        try:
            for line in lines:
                sink.write(line + "\n")  # one whole line per write: an interruption leaves whole lines
                written += 1
                if bar is not None:
                    bar.update(1)
                if on_line is not None:
                    on_line(written)
        except KeyboardInterrupt:
            return Outcome(written, skipped, True)
        finally:
            sink.flush()
            if bar is not None:
                bar.close()
    return Outcome(written, skipped, False)


def _results(items: Iterator[tuple[int, str]], workers: int, task: Task = SOLVE) -> Iterator[str]:
    if workers <= 1:
        yield from (solve_line(item, task) for item in items)
        return
    window = threading.BoundedSemaphore(WINDOW_PER_WORKER * workers)
    stopping = threading.Event()

    def bounded() -> Iterator[tuple[int, str]]:
        for item in items:
            # the pool's feeder thread waits here: at most a window of lines in memory; it looks up
            # now and then so that a stopped run (Ctrl-C, an early close) can end the pool
            while not window.acquire(timeout=0.1):
                if stopping.is_set():
                    return
            yield item

    # forkserver: workers fork from a clean server that has imported the solver once (fast to start,
    # and safe: the server has none of this process's threads); the imports are done before it forks
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([__name__])
    pool = context.Pool(workers, initializer=_quiet_worker)
    try:
        for line in pool.imap(functools.partial(solve_line, task=task), bounded(), chunksize=CHUNK):
            window.release()
            yield line
        pool.close()
    finally:
        stopping.set()
        pool.terminate()
        pool.join()


def _progress(source: Path, done: int, show: bool) -> Any:
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=count_lines(source), initial=done, unit="spec", dynamic_ncols=True, file=sys.stderr)
