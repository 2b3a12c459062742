"""JSON Lines batches: one spec a line in, one result (or error object) a line out, in order.

    graspopt batch IN.jsonl -o OUT.jsonl [--workers N] [--resume]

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
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import GraspoptError, SpecError, error_body, status_of
from .jsontext import strict_json
from .solve import solve
from .spec import parse_spec

#: Lines in flight at most, per worker; lines sent to a worker at a time.
WINDOW_PER_WORKER = 64
CHUNK = 16


def _dump(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def solve_line(item: tuple[int, str]) -> str:
    """One input line → one output line (without its newline); never raises for the line's fault."""
    number, text = item
    try:
        if not text.strip():
            raise SpecError([("spec", "empty line: give one spec per line")])
        return _dump(solve(parse_spec(strict_json(text, field="spec"))))
    except GraspoptError as exc:
        status, errors = status_of(exc)
        return _dump({"line": number, "status_code": status, "error": error_body(errors)})
    except Exception as exc:  # noqa: BLE001 - a bug of ours on one line must not lose the others
        return _dump({"line": number, "status_code": 500, "error": error_body([("", f"internal error: {exc!r}")])})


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


@dataclass
class Outcome:
    written: int
    skipped: int
    interrupted: bool


def run(source: Path, out: Path, workers: int = 1, resume: bool = False, progress: bool | None = None) -> Outcome:
    """Solve every line of ``source`` into ``out`` (see the module docstring)."""
    skipped = complete_lines(out) if resume else 0
    items = _lines(source, skipped)
    written = 0
    bar = _progress(source, skipped, sys.stderr.isatty() if progress is None else progress)
    with out.open("a" if resume else "w", encoding="utf-8") as sink:
        try:
            for line in _results(items, workers):
                sink.write(line + "\n")  # one whole line per write: an interruption leaves whole lines
                written += 1
                if bar is not None:
                    bar.update(1)
        except KeyboardInterrupt:
            return Outcome(written, skipped, True)
        finally:
            sink.flush()
            if bar is not None:
                bar.close()
    return Outcome(written, skipped, False)


def _results(items: Iterator[tuple[int, str]], workers: int) -> Iterator[str]:
    if workers <= 1:
        yield from map(solve_line, items)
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
        for line in pool.imap(solve_line, bounded(), chunksize=CHUNK):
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
