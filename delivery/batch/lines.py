"""One line of a batch file: its spec in, its result or error object out (the unit of work of every
engine: a worker process, a Ray task or the caller's own process)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from graspopt.service.statuses import entry_error, error_body
from graspopt.solver.kernels import hold_blas_to_one_thread
from graspopt.solver.model.errors import GraspoptError, SpecError
from graspopt.solver.model.jsontext import strict_json
from graspopt.solver.model.spec import GraspSpec
from graspopt.solver.results.solve import solve

#: Lines sent to a worker at a time.
CHUNK = 16


def _dump(obj: Any) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


@dataclass(frozen=True)
class Task:
    """What each line's spec gets: ``solve``, or ``evaluate`` with these directions (picklable)."""

    kind: str = "solve"
    directions: Any = "axes"
    min_friction: bool = False

    def __call__(self, spec: GraspSpec | dict[str, Any]) -> dict[str, Any]:
        if self.kind == "evaluate":
            from graspopt.solver.quality import evaluate

            return evaluate(spec, directions=self.directions, min_friction=self.min_friction)
        return solve(spec)


SOLVE = Task()


def solve_line(item: tuple[int, str], task: Task = SOLVE) -> str:
    """One input line → one output line (without its newline); never raises for the line's fault."""
    number, text = item
    try:
        if not text.strip():
            raise SpecError([("spec", "empty line: give one spec per line")])
        # the line's object as it is: solve() remembers what it validated, so a file that sweeps one
        # grasp through many loads validates its geometry once (a new geometry costs the same)
        return _dump(task(_parsed(number, text)))
    except GraspoptError as exc:
        return _dump({"line": number} | entry_error(exc))
    except Exception as exc:  # noqa: BLE001 - a bug of ours on one line must not lose the others
        return _dump({"line": number, "status_code": 500, "error": error_body([("", f"internal error: {exc!r}")])})


def _parsed(number: int, text: str) -> Any:
    """The line's JSON; a line that is not UTF-8 (read with surrogate escapes) says so by number."""
    try:
        return strict_json(text, field="spec")
    except SpecError:
        try:
            text.encode("utf-8")
        except UnicodeEncodeError:
            raise SpecError([("spec", f"line {number} is not UTF-8 text")]) from None
        raise


def solve_chunk(chunk: list[tuple[int, str]], task: Task = SOLVE) -> list[str]:
    """Lines in, lines out, in order (the unit of work of a worker or a Ray task)."""
    hold_blas_to_one_thread()  # a Ray worker runs many tasks: this sets it once
    return [solve_line(item, task) for item in chunk]
