"""Bounded load test of the real service on loopback: requests/s and latency, zero errors.

    python benchmarks/load_test.py [--workers N] [--connections 8] [--duration 5] [--batch 256]

Starts ``graspopt serve`` (the default settings unless told otherwise) on a free
127.0.0.1 port, POSTs the paper's 4.4 spec to /v1/solve for a fixed time over a
fixed number of connections with wrk (Debian package ``wrk``), or with a small
threaded httpx client when wrk is not installed. Then, in the same run, it POSTs
batches of ``--batch`` copies of the spec to /v1/solve/batch over two connections
and reports specs/s against the per-request rate. Then it stops the server.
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

import httpx
from graspopt.solver.model.examples import example

RESULTS = Path(__file__).parent / "results"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int, workers: int | None) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "graspopt.cli", "serve", "--host", "127.0.0.1", "--port", str(port)]
    if workers:
        cmd += ["--workers", str(workers)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError("server did not start")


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
    if "Requests/sec" not in out:
        raise RuntimeError(f"wrk said:\n{out}")
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    sock = re.search(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)", out)
    errors = (int(non2xx.group(1)) if non2xx else 0) + (sum(map(int, sock.groups())) if sock else 0)
    return {
        "requests_per_s": float(re.search(r"Requests/sec:\s+([\d.]+)", out).group(1)),  # type: ignore[union-attr]
        "p50_ms": _ms(re.search(r"50%\s+(\S+)", out).group(1)),  # type: ignore[union-attr]
        "p99_ms": _ms(re.search(r"99%\s+(\S+)", out).group(1)),  # type: ignore[union-attr]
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
    ap.add_argument("--connections", type=int, default=8)
    ap.add_argument("--duration", type=int, default=5, help="seconds")
    ap.add_argument("--spec", default="paper-4.4")
    ap.add_argument("--batch", type=int, default=256, help="specs per /v1/solve/batch request (0: no batch test)")
    args = ap.parse_args()
    port = free_port()
    proc = start_server(port, args.workers)
    url = f"http://127.0.0.1:{port}/v1/solve"
    body = json.dumps(example(args.spec))
    try:
        for _ in range(20):  # warm: imports, caches, the persistent solver
            assert httpx.post(url, content=body, headers={"content-type": "application/json"}).status_code == 200
        tool = "wrk" if shutil.which("wrk") else "httpx"
        run = with_wrk if tool == "wrk" else with_httpx
        stats = run(url, body, args.connections, args.duration)
        batch = None
        if args.batch:
            many = json.dumps({"specs": [example(args.spec)] * args.batch})
            batch = run(url.replace("/v1/solve", "/v1/solve/batch"), many, 2, args.duration)
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    workers = args.workers or int(os.environ.get("GRASPOPT_WORKERS", "0")) or "default"
    line = (
        f"{args.spec}: {stats['requests_per_s']:.0f} solves/s, p50 {stats['p50_ms']:.2f} ms, "
        f"p99 {stats['p99_ms']:.2f} ms, {stats['requests']:.0f} requests, {stats['errors']:.0f} errors "
        f"({tool}, {args.connections} connections, {args.duration} s, workers {workers})"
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
    if stats["errors"] or (batch is not None and batch["errors"]):
        sys.exit(1)


if __name__ == "__main__":
    main()
