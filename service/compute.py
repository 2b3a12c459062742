"""Where a request's work runs: inline when provably small, else in a killable worker process.

* **Inline**: a body of at most ``inline_max_bytes`` whose spec is small (few
  contacts and joints, the Clarabel fast path, no URDF) is parsed, validated
  and solved on the event loop: well under a millisecond, cheaper than any hop.
* **Worker processes** (pebble's ``ProcessPool``): everything else. Each task
  has the request's compute budget (``compute_budget_s``); a task that exceeds
  it is stopped by terminating its worker process, which the pool replaces,
  and the request is answered 503. A worker that crashes takes only its own
  request with it (answered 422: the spec cannot be computed). Workers run at
  a lower CPU priority (``compute_nice``) than the serving process.
* **Deadline**: the budget counts from the request's arrival, time spent waiting for a free
  worker included. A task still queued at its deadline is dropped; a running one is stopped
  by ending its process: SIGTERM, then SIGKILL after ``TERM_GRACE_S`` (a worker inside one long
  LAPACK call cannot run the SIGTERM handler until the call returns, seconds later).
* **Batches** are split over the worker processes: each computes a contiguous share of
  the entries, and the shares are joined in order (so a batch uses every core).
* **Admission**: each request costs ``1 + body bytes // 8 KiB`` units (a batch
  is admitted as a whole); when the units in flight would exceed
  ``max_pending_cost`` the request is answered 503 with ``Retry-After``
  instead of queueing without limit.

Memory: each worker process has its own cache, bounded by ``cache_bytes``, as
is the serving process's; so a service holds at most (``compute_processes`` +
1) × ``cache_bytes`` of cached grasps per uvicorn worker.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import threading
from collections.abc import Awaitable, Callable
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any

import pebble
from graspopt.service.statuses import http_status
from graspopt.solver import cache, strict_json
from graspopt.solver.kernels import hold_blas_to_one_thread
from graspopt.solver.model.errors import SpecError
from pebble import ProcessExpired, ProcessPool
from starlette.requests import Request
from starlette.responses import Response

from . import work
from .settings import Settings, get_settings

COST_UNIT_BYTES = 8192

#: Seconds a stopped worker gets to exit on SIGTERM before SIGKILL: its work is discarded anyway,
#: so the answer is due within the budget plus this (and pebble's 0.1 s poll).
TERM_GRACE_S = 0.2


def _init_worker(cache_bytes: int, nice: int, max_components: int) -> None:
    cache.shared.resize(cache_bytes)
    work.max_components = max_components
    hold_blas_to_one_thread()  # the workers share the cores with the serving process
    # below the serving process's priority: a long computation must not delay the small inline
    # solves and /healthz that the serving process answers (on a 2-core machine they share cores)
    os.nice(nice)


class Compute:
    """The worker pool and the admission counter of one serving process (created on first use)."""

    def __init__(self, settings: Settings):
        self.settings = settings
        self._pool: ProcessPool | None = None
        self._lock = threading.Lock()
        self.in_flight = 0  # cost units admitted and not yet answered (event-loop thread only)
        self._warming: list[Any] = []  # the start-up tasks of the worker processes

    @property
    def pool(self) -> ProcessPool:
        with self._lock:
            if self._pool is None:
                pebble.CONSTS.term_timeout = TERM_GRACE_S  # pebble's documented knob (3 s by default)
                # spawn, not fork: the serving process has threads (and a running event loop)
                self._pool = ProcessPool(
                    max_workers=self.settings.compute_processes,
                    initializer=_init_worker,
                    initargs=(self.settings.cache_bytes, self.settings.compute_nice, self.settings.max_components),
                    context=multiprocessing.get_context("spawn"),
                )
            return self._pool

    def warm(self) -> None:
        """Start the workers now (their first import takes a second or two), not on the first request."""
        self._warming = [
            self.pool.schedule(work.from_body, args=(work.analyse, b"{}"))
            for _ in range(self.settings.compute_processes)
        ]

    @property
    def ready(self) -> bool:
        """Whether the worker processes have started (each answered its start-up task)."""
        return all(task.done() for task in self._warming)

    def close(self) -> None:
        with self._lock:
            if self._pool is not None:
                self._pool.stop()
                self._pool.join(timeout=5)
                self._pool = None

    def cost(self, body: bytes) -> int:
        return min(1 + len(body) // COST_UNIT_BYTES, self.settings.max_pending_cost)

    async def reply(self, request: Request, compute: work.Work, inline: bool = False, **options: Any) -> Response:
        """Compute the request's answer where it belongs, within its budget (``inline``: on the
        event loop when the body is provably small, see :func:`service.work.is_small`)."""
        body = await request.body()
        s = self.settings
        if inline and len(body) <= s.inline_max_bytes:
            try:
                data = strict_json(body)
            except SpecError as exc:
                return _response(work.error_reply(*http_status(exc)))
            if work.is_small(data, s.inline_max_contacts):
                return _response(compute(data, **options))
        return await self._admitted(body, lambda deadline: self._run(compute, body, options, deadline))

    async def reply_batch(self, request: Request, compute: work.Work, **options: Any) -> Response:
        """A batch's answer: its entries split over every worker process (``compute`` takes ``part``)."""
        body = await request.body()
        return await self._admitted(body, lambda deadline: self._batch(compute, body, options, deadline))

    async def _admitted(self, body: bytes, run: Callable[[float], Awaitable[work.Reply]]) -> Response:
        """``run(deadline)`` if the service has room for ``body``'s cost, else 503 at once."""
        s = self.settings
        deadline = asyncio.get_running_loop().time() + s.compute_budget_s
        cost = self.cost(body)
        if self.in_flight + cost > s.max_pending_cost:
            return _busy(f"the service is at capacity ({self.in_flight} of {s.max_pending_cost} units in flight)")
        self.in_flight += cost
        try:
            return _response(await run(deadline))
        except FutureTimeout:
            return _busy(
                f"the computation took longer than its budget of {s.compute_budget_s:g} s and was stopped: "
                "send a smaller spec (fewer contacts, the clarabel solver), or raise GRASPOPT_COMPUTE_BUDGET_S",
                retry=False,
            )
        except ProcessExpired as exc:
            return _response(work.error_reply(422, [("body", f"this request crashed its worker process ({exc})")]))
        finally:
            self.in_flight -= cost

    async def _run(self, compute: work.Work, body: bytes, options: dict[str, Any], deadline: float) -> work.Reply:
        """One task on the pool, done by ``deadline`` (the event loop's clock) or stopped; a client
        that goes away stops it too."""
        left = deadline - asyncio.get_running_loop().time()
        if left <= 0.0:
            raise FutureTimeout()
        # pebble's own timeout counts from the task's start, so it only backs up the deadline
        future = self.pool.schedule(work.from_body, args=(compute, body), kwargs=options, timeout=left)
        try:
            return await asyncio.wait_for(asyncio.wrap_future(future), left)
        except TimeoutError:  # queued or running at the deadline: dropped, or its worker ended
            future.cancel()
            raise FutureTimeout() from None
        except asyncio.CancelledError:
            future.cancel()
            raise

    async def _batch(self, compute: work.Work, body: bytes, options: dict[str, Any], deadline: float) -> work.Reply:
        """A batch split over every worker process: each parses the body and computes its share
        of the entries (contiguous, in order); the shares' JSON arrays are joined here unparsed."""
        n = self.settings.compute_processes
        max_bytes = options.pop("max_bytes")
        shares = (self._run(compute, body, options | {"part": (k, n)}, deadline) for k in range(n))
        parts = await asyncio.gather(*shares)
        refused = next((p for p in parts if p.status != 200), None)
        if refused is not None:  # the body itself is refused: every share says the same
            return refused
        content = b'{"results":[' + b",".join(p.content[1:-1] for p in parts if p.content != b"[]") + b"]}"
        return work.results_reply(content, max_bytes)


def _response(reply: work.Reply) -> Response:
    return Response(reply.content, status_code=reply.status, media_type=reply.media_type)


def _busy(message: str, retry: bool = True) -> Response:
    response = _response(work.error_reply(503, [("", message)]))
    if retry:
        response.headers["Retry-After"] = "1"
    return response


def compute_of(request: Request) -> Compute:
    return request.app.state.compute  # type: ignore[no-any-return]


def create(settings: Settings | None = None) -> Compute:
    return Compute(settings or get_settings())
