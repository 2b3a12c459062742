"""The Ray engine of JSON Lines batches: ``graspopt batch … --engine ray [--address …]``.

Lines are cut into chunks, each chunk is one Ray task (:func:`graspopt.batch.lines.solve_chunk`),
and the results are taken back in input order. At most a window of chunks is in flight
(four per CPU of the cluster), so memory stays flat however long the file is, and the
output, the error lines and ``--resume`` are those of the local engine.

Without ``--address`` a local Ray instance is started with ``--workers`` CPUs and stopped
at the end; with one (``auto``, or ``ray://host:10001``), the driver joins that cluster,
whose nodes must have graspopt installed (``pip install graspopt[ray]``).
"""

from __future__ import annotations

import itertools
import socket
from collections import deque
from collections.abc import Iterator
from typing import Any

from graspopt.solver.model.errors import RayNotAvailable

from .lines import CHUNK, SOLVE, Task, solve_chunk

#: Chunks in flight per CPU of the cluster.
CHUNKS_PER_CPU = 4


def _ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise RayNotAvailable(f"the ray engine needs Ray ({exc}): pip install 'graspopt[ray]'") from None
    return ray


def _reachable(address: str | None, timeout: float = 5.0) -> None:
    """Refuse an address nothing answers at, at once: Ray itself would retry it for ever."""
    if address is None or address == "auto":
        return
    where = address.removeprefix("ray://")
    host, _, port = where.rpartition(":")
    if not host or not port.isdigit():
        raise RayNotAvailable(f"--address: give auto, HOST:PORT or ray://HOST:PORT, got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise RayNotAvailable(f"--address {address}: no Ray cluster answers there ({exc.strerror or exc})") from None


def _chunks(items: Iterator[tuple[int, str]]) -> Iterator[list[tuple[int, str]]]:
    while chunk := list(itertools.islice(items, CHUNK)):
        yield chunk


def results(items: Iterator[tuple[int, str]], workers: int, address: str | None, task: Task = SOLVE) -> Iterator[str]:
    """The output lines of ``items``, in order, computed by Ray tasks."""
    ray = _ray()
    started = not ray.is_initialized()
    if started:
        _reachable(address)
        try:
            ray.init(
                address=address,
                num_cpus=None if address else workers,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        except ConnectionError as exc:
            raise RayNotAvailable(f"--address {address}: {exc}") from None
    remote = ray.remote(num_cpus=1)(solve_chunk)
    cpus = int(ray.cluster_resources().get("CPU", workers))
    window: deque[Any] = deque()
    try:
        for chunk in _chunks(items):
            window.append(remote.remote(chunk, task))
            if len(window) >= CHUNKS_PER_CPU * max(cpus, 1):
                yield from ray.get(window.popleft())
        while window:
            yield from ray.get(window.popleft())
    finally:
        for ref in window:  # an interrupted run: stop what is still queued
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
