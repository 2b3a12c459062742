"""A real `graspopt serve` for the tests: started on a free loopback port, waited for, stopped."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import httpx


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(**settings: str) -> tuple[subprocess.Popen, str]:
    """A server with ``GRASPOPT_<NAME>`` settings (access log off); returns it and its URL once it
    is ready (/readyz: its worker processes started, as a load balancer would wait for)."""
    port = free_port()
    env = os.environ | {"GRASPOPT_ACCESS_LOG": "false"} | {f"GRASPOPT_{k.upper()}": v for k, v in settings.items()}
    proc = subprocess.Popen(
        [sys.executable, "-m", "graspopt.cli", "serve", "--host", "127.0.0.1", "--port", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"{url}/readyz", timeout=1).status_code == 200:
                return proc, url
        except httpx.HTTPError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError(f"server did not start: {proc.stderr.read().decode() if proc.stderr else ''}")
