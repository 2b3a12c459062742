"""Bounded load test of the real service on loopback: requests/s and latency, zero errors,
side by side with the ten-line service a user would write (benchmarks/naive_service.py).

    python benchmarks/load_test.py [--workers N] [--connections 16] [--duration 5] [--batch 256]

Starts ``graspopt serve`` (the default settings unless told otherwise) on a free
127.0.0.1 port, POSTs the paper's 4.4 spec to /v1/solve for a fixed time over a
fixed number of connections with wrk (Debian package ``wrk``: one thread, keep-alive),
or with a small threaded httpx client when wrk is not installed. Then, in the same
run, it POSTs batches of ``--batch`` copies of the spec to /v1/solve/batch over two
connections and reports specs/s against the per-request rate, and stops the server.
Then it starts the naive service and loads its /v1/solve the same way: the ratio of
the two rates is the price of the service's guarantees. The two take turns
(``--rounds``, graspopt first) so that the machine's noise falls on both.
Only loopback traffic, bounded in time.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
from graspopt.solver.model.examples import example

RESULTS = Path(__file__).parent / "results"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int, workers: int | None, naive: bool = False) -> subprocess.Popen:
    """``graspopt serve`` (or the naive service) on ``port``, once it answers."""
    if naive:
        cmd = [sys.executable, str(Path(__file__).parent / "naive_service.py"), str(port)]
    else:
        cmd = [sys.executable, "-m", "graspopt.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
        cmd += ["--workers", str(workers)] if workers else []
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1)  # any answer: it is up
            return proc
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError("server did not start")


def ready(port: int, naive: bool) -> None:
    """Wait for graspopt's /readyz (its worker processes started: until then their imports share
    the cores); the naive service has none to wait for."""
    deadline = time.monotonic() + 60
    while not naive and httpx.get(f"http://127.0.0.1:{port}/readyz", timeout=5).status_code != 200:
        if time.monotonic() > deadline:
            raise RuntimeError("the service's workers did not start")
        time.sleep(0.2)


def load(port: int, body: str, connections: int, duration: int) -> dict[str, float]:
    """Warm the server's /v1/solve (imports, caches, the persistent solver), then load it."""
    url = f"http://127.0.0.1:{port}/v1/solve"
    for _ in range(20):
        assert httpx.post(url, content=body, headers={"content-type": "application/json"}).status_code == 200
    return (with_wrk if shutil.which("wrk") else with_httpx)(url, body, connections, duration)


def served(naive: bool, workers: int | None, body: str, args: argparse.Namespace) -> dict[str, Any]:
    """One server's per-request figures (and, for graspopt's, the batch's), the server stopped after."""
    port = free_port()
    proc = start_server(port, workers, naive)
    try:
        ready(port, naive)
        out: dict[str, Any] = {"stats": load(port, body, args.connections, args.duration), "batch": None}
        if args.batch and not naive:
            url = f"http://127.0.0.1:{port}/v1/solve/batch"
            many = json.dumps({"specs": [json.loads(body)] * args.batch})
            out["batch"] = (with_wrk if shutil.which("wrk") else with_httpx)(url, many, 2, args.duration)
        return out
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def _ms(text: str) -> float:
    value, unit = re.match(r"([\d.]+)(us|ms|s|m)", text).groups()  # type: ignore[union-attr]
    return float(value) * {"us": 1e-3, "ms": 1.0, "s": 1e3, "m": 6e4}[unit]


def with_wrk(url: str, body: str, connections: int, duration: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "body.json").write_text(body)
        script = Path(tmp) / "post.lua"
        script.write_text(
            f'local f = io.open("{tmp}/body.json"); wrk.body = f:read("*a"); f:close()\n'
            'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
        )
        out = subprocess.run(
            ["wrk", "-t1", f"-c{connections}", f"-d{duration}s", "--latency", "-s", str(script), url],
            capture_output=True,
            text=True,
            timeout=duration + 30,
        ).stdout
    # the percentiles' own lines: "75.99%" can stand in the stdev column of the lines above them
    p50, p99 = (re.search(rf"^\s*{p}%\s+(\S+)", out, re.MULTILINE) for p in (50, 99))
    if "Requests/sec" not in out or p50 is None or p99 is None:
        raise RuntimeError(f"wrk said:\n{out}")
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    sock = re.search(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)", out)
    errors = (int(non2xx.group(1)) if non2xx else 0) + (sum(map(int, sock.groups())) if sock else 0)
    return {
        "requests_per_s": float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1)),  # type: ignore[union-attr]
        "p50_ms": _ms(p50.group(1)),
        "p99_ms": _ms(p99.group(1)),
        "requests": float(re.search(r"(\d+) requests in", out).group(1)),  # type: ignore[union-attr]
        "errors": float(errors),
    }


def with_httpx(url: str, body: str, connections: int, duration: int) -> dict[str, float]:
    latencies: list[float] = []
    errors = [0]
    stop = time.monotonic() + duration
    lock = threading.Lock()

    def worker() -> None:
        with httpx.Client() as c:
            while time.monotonic() < stop:
                t = time.perf_counter()
                r = c.post(url, content=body, headers={"content-type": "application/json"})
                dt = time.perf_counter() - t
                with lock:
                    latencies.append(dt)
                    errors[0] += r.status_code != 200

    threads = [threading.Thread(target=worker) for _ in range(connections)]
    start = time.monotonic()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.monotonic() - start
    q = statistics.quantiles(latencies, n=100)
    return {
        "requests_per_s": len(latencies) / elapsed,
        "p50_ms": q[49] * 1e3,
        "p99_ms": q[98] * 1e3,
        "requests": float(len(latencies)),
        "errors": float(errors[0]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None, help="default: the service's default settings")
    ap.add_argument("--connections", type=int, default=16)
    ap.add_argument("--duration", type=int, default=5, help="seconds")
    ap.add_argument("--rounds", type=int, default=2, help="turns of graspopt, then the naive service")
    ap.add_argument("--spec", default="paper-4.4")
    ap.add_argument("--batch", type=int, default=256, help="specs per /v1/solve/batch request (0: no batch test)")
    args = ap.parse_args()
    body = json.dumps(example(args.spec))
    ours, naive = [], []
    for _ in range(args.rounds):
        ours.append(served(False, args.workers, body, args))
        naive.append(served(True, None, body, args))
    tool = "wrk" if shutil.which("wrk") else "httpx"
    workers = args.workers or int(os.environ.get("GRASPOPT_WORKERS", "0")) or "default"
    best = max(ours, key=lambda r: r["stats"]["requests_per_s"])
    stats, batch = best["stats"], best["batch"]
    rates = [r["stats"]["requests_per_s"] for r in ours]
    naive_rates = [r["stats"]["requests_per_s"] for r in naive]
    line = (
        f"{args.spec}: {stats['requests_per_s']:.0f} solves/s, p50 {stats['p50_ms']:.2f} ms, "
        f"p99 {stats['p99_ms']:.2f} ms, {stats['requests']:.0f} requests, {stats['errors']:.0f} errors "
        f"({tool}, {args.connections} connections, {args.duration} s, workers {workers})"
    )
    line += (
        f"\nnaive ten-line service: {max(naive_rates):.0f} solves/s; graspopt serve / naive "
        f"{statistics.median(rates) / statistics.median(naive_rates):.2f}x (medians of {args.rounds} turns each: "
        + ", ".join(f"{a:.0f}/{b:.0f}" for a, b in zip(rates, naive_rates, strict=True))
        + ")"
    )
    if batch is not None:
        specs = batch["requests_per_s"] * args.batch
        line += (
            f"\n{args.spec} batches of {args.batch}: {specs:.0f} specs/s "
            f"({specs / stats['requests_per_s']:.1f}x the per-request rate), p50 {batch['p50_ms']:.1f} ms, "
            f"{batch['errors']:.0f} errors ({tool}, 2 connections)"
        )
    print(line)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "load.txt").write_text(line + "\n")
    errors = [r["stats"]["errors"] + (r["batch"]["errors"] if r["batch"] else 0) for r in ours + naive]
    if any(errors):
        sys.exit(1)


if __name__ == "__main__":
    main()
