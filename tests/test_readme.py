"""The README's shown outputs cannot drift: each ``$ graspopt …`` command it shows is run,
and its output compared with what the README shows (numbers to the shown precision).

A shown ``...`` line ends the comparison (the rest is left out on purpose).
After a change that alters an output, regenerate the README's blocks with

    .venv/bin/python -m tests.test_readme --write

and read the diff before committing it.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
BIN = Path(sys.executable).parent  # the venv's bin: as after `. .venv/bin/activate`
# what the machine decides, not the grasp: timings, and the solver's iteration count (its path
# through the same program differs with BLAS's kernels: 8 iterations here, 10 under Prescott's)
TIMING = re.compile(r"\d+ µs|\d+ iterations")
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


@dataclass
class Shown:
    command: str
    output: list[str]  # up to a "..." line, which is not included
    truncated: bool
    start: int  # line index of the command in the README
    end: int  # line index after its output


def shown_commands(text: str) -> list[Shown]:
    """Every ``$ graspopt …`` command of the README's plain code blocks, with its shown output."""
    lines = text.splitlines()
    out: list[Shown] = []
    fence = None
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            fence = None if fence is not None else line[3:].strip()
            i += 1
            continue
        if fence == "" and line.startswith("$ graspopt "):
            j = i + 1
            while j < len(lines) and not lines[j].startswith(("$ ", "```")):
                j += 1
            body = lines[i + 1 : j]
            cut = next((k for k, b in enumerate(body) if b.strip() == "..."), None)
            out.append(Shown(line[2:], body if cut is None else body[:cut], cut is not None, i, j))
            i = j
            continue
        i += 1
    return out


def run(command: str) -> list[str]:
    """Run a README command as a user would, in a fresh directory, stderr with stdout."""
    env = os.environ | {"PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", "COLUMNS": "80"}
    with tempfile.TemporaryDirectory() as cwd:
        done = subprocess.run(
            ["bash", "-c", command], cwd=cwd, env=env, capture_output=True, text=True, timeout=300, check=False
        )
    # the README shows stderr where it appears: one-line errors, before `echo "exit $?"`'s line
    text = done.stderr + done.stdout if done.stderr else done.stdout
    return text.rstrip("\n").splitlines()


def _matches(shown: str, actual: str) -> bool:
    """Same words; each shown number equal to the actual one to the precision shown
    (timings, ``123 µs``, and iteration counts vary from machine to machine and are not compared)."""
    shown, actual = TIMING.sub("µs", shown), TIMING.sub("µs", actual)
    s_parts, a_parts = NUMBER.split(shown), NUMBER.split(actual)
    s_nums, a_nums = NUMBER.findall(shown), NUMBER.findall(actual)
    if len(s_nums) != len(a_nums):
        return False
    if [" ".join(p.split()) for p in s_parts] != [" ".join(p.split()) for p in a_parts]:
        return False
    for s, a in zip(s_nums, a_nums, strict=True):
        mantissa = s.lower().split("e")[0]
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        exponent = int(s.lower().split("e")[1]) if "e" in s.lower() else 0
        # a number shown with 4 significant digits matches any value that rounds to it
        if abs(float(s) - float(a)) > 0.5 * 10.0 ** (exponent - decimals) * (1 + 1e-9):
            return False
    return True


CASES = shown_commands(README.read_text(encoding="utf-8"))


def test_the_readme_shows_commands():
    assert len(CASES) >= 8, [c.command for c in CASES]


@pytest.mark.parametrize("case", CASES, ids=[c.command[:60] for c in CASES])
def test_readme_output_is_what_the_command_prints(case):
    actual = run(case.command)
    if case.truncated:
        actual = actual[: len(case.output)]
    assert len(actual) == len(case.output), (
        f"{case.command}: prints {len(actual)} lines, README shows {len(case.output)}"
    )
    for shown, got in zip(case.output, actual, strict=True):
        assert _matches(shown, got), (
            f"{case.command}\n  README: {shown}\n  prints: {got}\n(regenerate: python -m tests.test_readme --write)"
        )


def test_the_python_examples_run():
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    namespace: dict = {}
    for block in blocks:  # in order, one namespace: later blocks use earlier names
        exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - our own README
    assert namespace["a"]["e"] == 2 and namespace["r"]["status"] == "optimal"
    assert [x["status"] for x in namespace["sweep"]] == ["optimal"] * 3


def write() -> None:
    """Regenerate every shown output from a real run (truncated blocks keep their length)."""
    lines = README.read_text(encoding="utf-8").splitlines()
    for case in reversed(shown_commands("\n".join(lines))):
        actual = run(case.command)
        if case.truncated:
            actual = actual[: len(case.output)] + ["  ..."]
        lines[case.start + 1 : case.end] = actual
    README.write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        write()
    else:
        sys.exit("usage: python -m tests.test_readme --write")
