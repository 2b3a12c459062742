"""A service that survives its callers: a real `graspopt serve` fed hostile and careless bodies.

Every body is generated here. Throughout, a poller asks /healthz every 50 ms;
at the end no answer may have been a 5xx, the server must still be the same
process, its memory (with its worker processes) under a stated bound, and
/healthz must have answered within 100 ms at the 99th percentile (and within
300 ms every time: a shared 2-core machine's scheduler can hold any process
back for about 0.1 s).
"""

from __future__ import annotations

import json
import multiprocessing
import socket
import statistics
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest
from graspopt.bench.grasps import random_grasp
from graspopt.solver.model.examples import example

from tests import servers
from tests.urdfs import chain, on_robot

RSS_BOUND_MB = 2048  # the server and its worker process, while it computes 256-contact grasps
HEALTHZ_P99_BOUND_S = 0.1
# every single poll: on a shared 2-core machine the scheduler alone can hold a process back ~0.1 s
HEALTHZ_MAX_BOUND_S = 0.3
# small solves must not queue behind the big ones, each of which runs for seconds (or its 2 s budget):
# starved, p99 would read ≥ 1 s. Alone this reads 16-20 ms; a full CI run once read 51 ms (the shared
# cores' scheduler), so the bound sits well above that noise and far below starvation
SMALL_P99_BOUND_S = 0.15
# a request over its budget is answered within the budget plus this: the worker gets 0.2 s to exit
# on SIGTERM before SIGKILL, pebble polls every 0.1 s, and the 2-core machine's scheduler adds noise
DEADLINE_MARGIN_S = 1.0


def rss_mb(pid: int) -> float:
    """Resident memory of a process and all its descendants [MiB] (from /proc)."""
    total = 0
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            total += int(line.split()[1])
    kids: list[str] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            kids += (task / "children").read_text().split()
        except OSError:
            continue
    return total / 1024 + sum(rss_mb(int(k)) for k in set(kids))


def _poll_healthz(url: str, stop: Any, out: Any) -> None:
    """In a process of its own: the test's client threads must not delay (through the GIL) what it measures."""
    times, statuses = [], []
    with httpx.Client(base_url=url, timeout=10) as c:
        while not stop.is_set():
            start = time.perf_counter()
            statuses.append(c.get("/healthz").status_code)
            times.append(time.perf_counter() - start)
            time.sleep(0.05)
    out.put((times, statuses))


@dataclass
class Watch:
    url: str
    process: subprocess.Popen
    healthz: list[float] = field(default_factory=list)
    statuses: list[int] = field(default_factory=list)
    peak_rss_mb: float = 0.0
    running: bool = True

    def sample_memory(self) -> None:
        while self.running:
            self.peak_rss_mb = max(self.peak_rss_mb, rss_mb(self.process.pid))
            time.sleep(0.05)


@pytest.fixture(scope="module")
def watched() -> Iterator[Watch]:
    proc, url = servers.start(
        compute_processes="1",  # one core computes, the other serves
        compute_budget_s="2",
        header_timeout_s="1",
        body_timeout_s="1",
        cache_bytes=str(64 * 2**20),
    )
    time.sleep(3)  # the worker process's imports
    watch = Watch(url, proc)
    sampler = threading.Thread(target=watch.sample_memory, daemon=True)
    sampler.start()
    ctx = multiprocessing.get_context("spawn")
    stop, out = ctx.Event(), ctx.Queue()
    poller = ctx.Process(target=_poll_healthz, args=(url, stop, out))
    poller.start()
    watch.stop_polling = lambda: _collect(watch, stop, out, poller)  # type: ignore[attr-defined]
    yield watch
    watch.running = False
    sampler.join(timeout=10)
    if poller.is_alive():
        stop.set()
        poller.join(timeout=10)
    proc.terminate()
    _, err = proc.communicate(timeout=30)
    assert proc.returncode in (0, -15), err.decode()[-2000:]


def _collect(w: Watch, stop: Any, out: Any, poller: Any) -> None:
    stop.set()
    times, statuses = out.get(timeout=30)
    poller.join(timeout=10)
    w.healthz += times
    w.statuses += statuses


def post(w: Watch, path: str, body: bytes, timeout: float = 60) -> httpx.Response:
    r = httpx.post(w.url + path, content=body, headers={"content-type": "application/json"}, timeout=timeout)
    assert r.status_code < 500 or r.status_code == 503, (r.status_code, r.text[:300])
    w.statuses.append(r.status_code)
    return r


def _urdf_spec(urdf: str, link: str | None = None) -> bytes:
    return json.dumps(on_robot(urdf, link)).encode()


def _error(r: httpx.Response) -> tuple[int, str, str]:
    (err, *_) = r.json()["errors"]
    return r.status_code, err["field"], err["message"]


def test_urdfs_that_crashed_or_exhausted_the_process_are_refused(watched):
    status, fld, msg = _error(post(watched, "/v1/solve", _urdf_spec(chain(4000))))  # ~570 KB: was a segfault
    assert (status, fld) == (413, "robot.urdf") and "more than the 1024 accepted" in msg
    status, fld, msg = _error(post(watched, "/v1/solve", _urdf_spec(chain(1000, "revolute"))))  # was 24 GB
    assert (status, fld, msg) == (413, "robot.urdf", "1000 movable joints, more than the 256 accepted")
    r = post(watched, "/v1/solve", _urdf_spec(chain(1, "revolute"), link="l1"))  # was a 500
    assert r.status_code == 200 and r.json()["analysis"]["q"] == 1


def test_a_body_that_stalled_the_event_loop_is_refused_quickly(watched):
    # what the mimic regular expression took hours over: a joint with an endless comment, 3.9 MB
    joint = '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
    joint += '<limit lower="-1" upper="1" effort="1" velocity="1"/><!-- ' + "<joint x " * 430_000
    urdf = f'<robot name="r"><link name="a"/><link name="b"/>{joint} --></joint></robot>'
    start = time.perf_counter()
    r = post(watched, "/v1/solve", _urdf_spec(urdf))
    assert r.status_code == 200 and time.perf_counter() - start < 5.0


def test_work_over_the_budget_is_stopped_and_answered_503(watched):
    # 256 contacts under 64-facet pyramids through OSQP: 138 s solved directly here, ~70 times the
    # budget, so no machine answers it in time (cvxpy's 5.5 s could, on a fast one: not used)
    big = random_grasp(256, seed=1) | {"friction_model": {"kind": "pyramid", "facets": 64}, "solver": "osqp"}
    start = time.perf_counter()
    r = post(watched, "/v1/solve", json.dumps(big).encode())
    assert r.status_code == 503, r.text[:200]
    assert "longer than its budget of 2 s and was stopped" in r.json()["message"]
    assert time.perf_counter() - start < 10.0
    _settled(watched)  # the stopped worker was replaced: the service still computes


def complete_contacts(n: int, seed: int = 1) -> dict[str, Any]:
    """A random grasp of ``n`` complete contacts (6 force components each) over 64 joints: its
    decomposition sits in LAPACK for seconds at a time."""
    spec = random_grasp(n, seed=seed)
    spec["joints"] = spec["joints"][:64]
    names = {j["name"] for j in spec["joints"]}
    for c in spec["contacts"]:
        c["model"] = "complete"
        if c["link"] not in names:
            c["link"] = None
    return spec


@pytest.fixture
def one_second() -> Iterator[Watch]:
    """A service of one compute process and a 1 s budget: the largest spec within the limits runs
    for 2.2 s in one kernel here, close to the module's 2 s budget on a fast machine."""
    proc, url = servers.start(compute_processes="1", compute_budget_s="1")
    yield Watch(url, proc)
    proc.terminate()
    proc.communicate(timeout=30)


def test_a_worker_inside_a_long_native_call_and_a_queued_request_answer_within_the_budget(one_second):
    """170 complete contacts (1020 components, within the limit) take 2.2 s in one LAPACK-bound
    kernel, whose worker cannot run its SIGTERM handler: it is killed at the 1 s budget. A second
    request, sent while the first holds the only worker, counts its wait: it too is answered by its
    budget."""
    watched = one_second
    stuck = json.dumps(complete_contacts(170)).encode()
    answers: dict[str, tuple[float, httpx.Response]] = {}

    def timed(name: str, path: str, delay: float) -> None:
        time.sleep(delay)
        start = time.perf_counter()
        r = post(watched, path, stuck)
        answers[name] = (time.perf_counter() - start, r)

    threads = [
        threading.Thread(target=timed, args=("running", "/v1/analyse", 0.0)),
        threading.Thread(target=timed, args=("queued", "/v1/solve", 0.5)),
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for name, (took, r) in answers.items():
        assert r.status_code == 503 and "budget of 1 s" in r.json()["message"], (name, r.text[:200])
        assert took < 1.0 + DEADLINE_MARGIN_S, f"{name}: answered after {took:.2f} s"
    _settled(watched)  # the killed worker was replaced


def test_a_spec_too_large_to_compute_is_refused_up_front_but_still_drawn(watched):
    """256 complete contacts (1536 components) would take ~14 s to decompose: 413 at once, naming the
    limit; /v1/scene needs only the geometry and answers it."""
    body = json.dumps(complete_contacts(256)).encode()
    for path in ("/v1/analyse", "/v1/solve", "/v1/plot"):
        start = time.perf_counter()
        status, fld, msg = _error(post(watched, path, body))
        assert (status, fld) == (413, "contacts") and msg.startswith("1536 force components"), (path, msg)
        assert "over the 1024 this service computes (GRASPOPT_MAX_COMPONENTS)" in msg
        assert time.perf_counter() - start < 1.5
    r = post(watched, "/v1/scene", body)
    assert r.status_code == 200 and len(r.json()["contacts"]) == 256


def test_a_batch_that_took_25_s_is_stopped_and_a_big_answer_refused(watched):
    big = json.dumps({"specs": [random_grasp(256, seed=s) for s in range(30)]}).encode()  # ~3.5 MB
    start = time.perf_counter()
    r = post(watched, "/v1/solve/batch", big)
    assert r.status_code == 503 and "budget" in r.json()["message"]
    assert time.perf_counter() - start < 10.0
    _settled(watched)
    r = post(watched, "/v1/solve/batch?bases=true", json.dumps({"specs": [random_grasp(24, seed=1)] * 3}).encode())
    assert r.status_code == 200 and all(x["analysis"]["E"] is not None for x in r.json()["results"])


def test_small_solves_stay_fast_while_two_clients_hammer_big_specs(watched):
    bodies = [json.dumps(random_grasp(256, seed=s)).encode() for s in range(3, 9)]
    stop = time.monotonic() + 12

    def hammer(k: int) -> None:
        i = k
        while time.monotonic() < stop:
            post(watched, "/v1/solve", bodies[i % len(bodies)], timeout=30)
            i += 2

    threads = [threading.Thread(target=hammer, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    small, body = [], json.dumps(example("paper-4.4")).encode()
    with httpx.Client(base_url=watched.url, timeout=10) as c:
        while time.monotonic() < stop:
            start = time.perf_counter()
            r = c.post("/v1/solve", content=body, headers={"content-type": "application/json"})
            small.append(time.perf_counter() - start)
            assert r.status_code == 200
            time.sleep(0.02)
    for t in threads:
        t.join()
    p99 = statistics.quantiles(small, n=100)[98]
    assert p99 < SMALL_P99_BOUND_S, f"small solves p99 {p99 * 1e3:.1f} ms over {len(small)} requests"


def _settled(w: Watch, within: float = 30.0) -> None:
    """Wait until a worker answers again: a request's budget counts its wait for a worker, and a
    worker stopped by an earlier test is replaced by a fresh process that first imports (~2-3 s)."""
    body, deadline = json.dumps(random_grasp(20, seed=2)).encode(), time.monotonic() + within
    while post(w, "/v1/solve", body).status_code != 200:
        assert time.monotonic() < deadline, "no worker answered again"


def test_careless_bodies_are_refused_with_the_field_named(watched):
    _settled(watched)  # after the hammering above: the deep body is parsed in a worker
    spec = json.dumps(example("paper-4.4"))
    duplicated = spec[:-1] + ', "load": {"force": [0, 0, 500]}}'
    assert _error(post(watched, "/v1/solve", duplicated.encode())) == (
        422,
        "body",
        "duplicate key 'load': each key may appear once in an object",
    )
    nul = json.dumps(example("paper-4.4") | {"contacts": [example("paper-4.4")["contacts"][0] | {"name": "c\u0000"}]})
    status, fld, msg = _error(post(watched, "/v1/solve", nul.encode()))
    assert (status, fld, msg) == (422, "contacts[0].name", "must not contain control characters")
    deep = ("[" * 100_000 + "]" * 100_000).encode()
    status, fld, msg = _error(post(watched, "/v1/solve", deep))
    assert (status, fld) == (422, "body") and "nested more than" in msg


def test_results_are_proportionate_to_requests(watched):
    _settled(watched)
    spec = random_grasp(24, seed=4)  # over the inline limit, and well inside the 2 s budget
    body = json.dumps(spec).encode()
    small = post(watched, "/v1/solve", body)
    full = post(watched, "/v1/solve?bases=true", body)
    assert small.status_code == full.status_code == 200
    assert small.json()["analysis"]["E"] is None and full.json()["analysis"]["E"] is not None
    assert len(small.content) < 0.2 * len(full.content)


def test_slow_clients_are_cut_off(watched):
    host, port = watched.url.removeprefix("http://").split(":")
    socks = []
    for _ in range(50):  # connections that never finish their headers
        s = socket.create_connection((host, int(port)))
        s.sendall(b"POST /v1/solve HTTP/1.1\r\nHost: x\r\n")
        socks.append(s)
    time.sleep(2.5)  # past the 1 s header deadline
    closed = 0
    for s in socks:
        s.settimeout(1)
        try:
            closed += s.recv(1) == b""
        except OSError:
            closed += 1
        s.close()
    assert closed == 50
    # a body that trickles in is answered 408
    with socket.create_connection((host, int(port))) as s:
        s.sendall(
            b"POST /v1/solve HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{"
        )
        s.settimeout(5)
        assert s.recv(100).startswith(b"HTTP/1.1 408")


def test_the_header_deadline_extends_only_methods_uvicorns_protocol_has():
    """HeaderDeadlineProtocol overrides asyncio's and httptools' callbacks on uvicorn's class and
    uses its loop and transport: if uvicorn renames one, this fails rather than the deadline
    silently never firing."""
    import inspect

    from graspopt.service.protocols import HeaderDeadlineProtocol
    from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

    overridden = [n for n, v in vars(HeaderDeadlineProtocol).items() if callable(v) and not n.startswith("_")]
    assert sorted(overridden) == ["connection_lost", "connection_made", "on_headers_complete", "on_response_complete"]
    for name in overridden:
        ours, theirs = getattr(HeaderDeadlineProtocol, name), getattr(HttpToolsProtocol, name)
        assert list(inspect.signature(ours).parameters) == list(inspect.signature(theirs).parameters), name
    source = inspect.getsource(HttpToolsProtocol)
    assert "self.loop = " in source and "self.transport = " in source


def test_throughout_healthz_answered_fast_and_the_process_stayed_small(watched):
    watched.stop_polling()
    assert watched.process.poll() is None, "the server died"
    assert all(s < 500 or s == 503 for s in watched.statuses)
    assert len(watched.healthz) > 20
    slowest, p99 = max(watched.healthz), statistics.quantiles(watched.healthz, n=100)[98]
    assert p99 < HEALTHZ_P99_BOUND_S, f"/healthz p99 {p99 * 1e3:.0f} ms ({len(watched.healthz)} polls)"
    assert slowest < HEALTHZ_MAX_BOUND_S, f"/healthz took {slowest * 1e3:.0f} ms once ({len(watched.healthz)} polls)"
    assert watched.peak_rss_mb < RSS_BOUND_MB, f"peak RSS {watched.peak_rss_mb:.0f} MiB"


def test_sigterm_answers_what_was_received_then_exits():
    proc, url = servers.start(compute_processes="1")
    answers: list[int] = []
    body = json.dumps(random_grasp(64, seed=5)).encode()  # computed in the worker: a few hundred ms

    def ask() -> None:
        r = httpx.post(f"{url}/v1/solve", content=body, headers={"content-type": "application/json"}, timeout=30)
        answers.append(r.status_code)

    t = threading.Thread(target=ask)
    t.start()
    time.sleep(0.3)  # the request is in flight
    proc.terminate()
    t.join(timeout=30)
    assert answers == [200]
    # uvicorn shuts down gracefully, then re-raises the signal so the exit status tells it
    assert proc.wait(timeout=15) in (0, -15)


@pytest.mark.parametrize("kind", ["list", "dict", "mixed"])
def test_nesting_is_refused_past_the_limit_exactly(kind):
    """A scalar counts one level below its container: 32 levels pass, 33 are refused, whether the
    deep branch is a list, an object, or hidden beside scalars and shallow branches."""
    from graspopt.solver.model.errors import SpecError
    from graspopt.solver.model.jsontext import MAX_DEPTH, strict_json

    def nested(levels: int) -> str:  # `levels` containers around a scalar: depth levels + 1
        if kind == "list":
            return "[" * levels + "1" + "]" * levels
        if kind == "dict":
            return '{"a":' * levels + "1" + "}" * levels
        return "[1, 2, {}, " * levels + "[]" + "]" * levels  # the deepest: an empty list, a level itself

    ok = MAX_DEPTH - 1
    strict_json(nested(ok))
    with pytest.raises(SpecError, match=f"nested more than {MAX_DEPTH} levels deep"):
        strict_json(nested(ok + 1))
