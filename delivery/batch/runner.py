"""Running a batch file: read lines as they are needed, write results in order, resume."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import local
from .lines import SOLVE, Task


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
        from . import ray_tasks  # only with the ray extra

        lines = ray_tasks.results(items, workers, address, task)
    else:
        lines = local.results(items, workers, task)  # its workers start now, before the bar's thread
    try:
        bar = _progress(source, skipped, sys.stderr.isatty() if progress is None else progress)
        return _write(lines, out, "a" if resume else "w", bar, skipped, on_line)
    finally:
        close = getattr(lines, "close", None)
        if close is not None:
            close()


def _write(
    lines: Iterator[str], out: Path, mode: str, bar: Any, skipped: int, on_line: Callable[[int], None] | None
) -> Outcome:
    written = 0
    with out.open(mode, encoding="utf-8") as sink:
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


def _progress(source: Path, done: int, show: bool) -> Any:
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=count_lines(source), initial=done, unit="spec", dynamic_ncols=True, file=sys.stderr)
