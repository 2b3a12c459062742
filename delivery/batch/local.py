"""The local engine: worker processes on this machine, results in input order, memory flat."""

from __future__ import annotations

import functools
import multiprocessing
import signal
import threading
from collections.abc import Generator, Iterator
from multiprocessing.pool import Pool

from graspopt.solver.kernels import hold_blas_to_one_thread

from . import lines
from .lines import CHUNK, SOLVE, Task, solve_line

#: Lines in flight at most, per worker.
WINDOW_PER_WORKER = 64


def _quiet_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    hold_blas_to_one_thread()  # workers share the cores: BLAS threads would only contend


def pool(workers: int) -> Pool:
    """``workers`` processes that have the solver imported.

    In a process of one thread they are forked from it: they start in milliseconds, sharing the
    imports it has made. With other threads running a fork could copy a lock one of them holds, so
    they fork from a forkserver instead, a clean process that imports the solver once (a second
    import, on start-up's clock).
    """
    if threading.active_count() == 1:
        return multiprocessing.get_context("fork").Pool(workers, initializer=_quiet_worker)
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([lines.__name__])
    return context.Pool(workers, initializer=_quiet_worker)


def results(items: Iterator[tuple[int, str]], workers: int, task: Task = SOLVE) -> Iterator[str]:
    """Each item's result line, in order. The workers start now, before the caller starts a thread
    of its own (a progress bar's), so that they can fork from it (:func:`pool`)."""
    if workers <= 1:
        return (solve_line(item, task) for item in items)
    return _Started(pool(workers), items, workers, task)


class _Started(Iterator[str]):
    """The lines of a pool that has started: closing it ends the pool even before the first line."""

    def __init__(self, workers_pool: Pool, items: Iterator[tuple[int, str]], workers: int, task: Task):
        self._pool = workers_pool
        self._lines = _in_order(workers_pool, items, workers, task)

    def __next__(self) -> str:
        return next(self._lines)

    def close(self) -> None:
        self._lines.close()
        self._pool.terminate()
        self._pool.join()


def _in_order(
    workers_pool: Pool, items: Iterator[tuple[int, str]], workers: int, task: Task
) -> Generator[str, None, None]:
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

    try:
        for line in workers_pool.imap(functools.partial(solve_line, task=task), bounded(), chunksize=CHUNK):
            window.release()
            yield line
        workers_pool.close()
    finally:
        stopping.set()
        workers_pool.terminate()
        workers_pool.join()
