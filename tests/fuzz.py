"""``make fuzz``: the property tests with new cases, pass after pass, for as long as asked.

``make test`` draws the same cases every run (the ``graspopt`` profile, tests/conftest.py). This
draws new ones (the ``fuzz`` profile): each pass runs every hypothesis test once, until the time is
up or a test fails. A failure's falsifying example is written to ``tests/cases/found/`` (one file
per find, named by test and time) and the run exits non-zero: pin it as an ``@example(...)`` of its
test (the file holds the call as hypothesis prints it), so that ``make test`` checks it every run.

    python tests/fuzz.py --minutes 30 [-- PYTEST_ARGS]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FOUND = ROOT / "tests" / "cases" / "found"

#: A falsifying example as hypothesis prints it, up to the next blank line.
_EXAMPLE = re.compile(r"^Falsifying (?:explicit )?example: (?P<test>\w+)\((?P<body>.*?)^\)", re.M | re.S)


def finds(output: str) -> list[tuple[str, str]]:
    """``(test, call)`` of each falsifying example in a pytest run's output."""
    return [(m["test"], f"{m['test']}({m['body']})") for m in _EXAMPLE.finditer(output)]


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="how long to draw new cases [min]")
    parser.add_argument("pytest_args", nargs="*", help="more pytest arguments (after --)")
    args = parser.parse_args(argv)
    command = [sys.executable, "-m", "pytest", "-m", "hypothesis", "--hypothesis-profile=fuzz", "-q", "-x",
               "-p", "no:cacheprovider", *args.pytest_args]  # fmt: skip
    deadline, passes = time.monotonic() + 60 * args.minutes, 0
    while time.monotonic() < deadline:
        run = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
        passes += 1
        if run.returncode not in (0, 5):  # 5: no tests selected
            found = finds(run.stdout)
            FOUND.mkdir(parents=True, exist_ok=True)
            stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime())
            for test, call in found or [("unknown", run.stdout[-20000:])]:
                path = FOUND / f"{test}-{stamp}.txt"
                path.write_text(call + "\n", encoding="utf-8")
                print(f"fuzz: pass {passes} failed {test}; its case is in {path.relative_to(ROOT)}: pin it as @example")
            print(run.stdout[-5000:])
            return 1
        print(f"fuzz: pass {passes} passed", flush=True)
    print(f"fuzz: {passes} passes, no failure")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
