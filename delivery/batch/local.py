"""The local engine: worker processes on this machine, results in input order, memory flat."""

from __future__ import annotations

import functools
import multiprocessing
import signal
import threading
from collections.abc import Iterator

from graspopt.solver.kernels import hold_blas_to_one_thread

from . import lines
from .lines import CHUNK, SOLVE, Task, solve_line

#: Lines in flight at most, per worker.
WINDOW_PER_WORKER = 64


def _quiet_worker() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    hold_blas_to_one_thread()  # workers share the cores: BLAS threads would only contend


def results(items: Iterator[tuple[int, str]], workers: int, task: Task = SOLVE) -> Iterator[str]:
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
    context.set_forkserver_preload([lines.__name__])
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
