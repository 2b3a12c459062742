"""The command line as a user runs it: ``python -m graspopt.cli`` in a process of its own."""

from __future__ import annotations

import subprocess
import sys


def graspopt(*args: str, stdin: str | None = None, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``graspopt ARGS`` with ``stdin`` as its input; its exit code and text output [s: timeout]."""
    return subprocess.run(
        [sys.executable, "-m", "graspopt.cli", *args], input=stdin, capture_output=True, text=True, timeout=timeout
    )
