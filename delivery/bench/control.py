"""The control step benchmark: GraspController on the Allegro power grasp, beside bare Clarabel.

A gentle controller runs on ``graspopt:allegro-power`` (10 contacts, 16 joints) at 100 Hz. Timed:
``step``, the controller's own control steps as it records them (read + solve + command), with
``reused`` and ``fresh`` the steps that solved their last linearisation and those that read the
geometry afresh, and ``relinearised`` the share of the latter; then, on the states those steps saw,
``read`` (the bridge's :meth:`~GraspController.spec_now`), ``solve`` (``solver.solve`` of that
spec, every cache cleared: each step a new geometry), ``bare`` (Clarabel alone, set up from each
step's program in its own form, made beforehand, and solved: the floor of a fresh step's solve,
with none of graspopt's Python) and ``bare_update`` (a set-up Clarabel solver of that program
updated with its ``q`` and ``b`` and solved: the floor of a reused step's solve).
"""

from __future__ import annotations

import dataclasses
import statistics
import time
import warnings
from typing import Any

import clarabel
import mujoco
from graspopt.mujoco import GraspController, initial_state, settle
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.kinematics.resolve import parse_spec
from graspopt.solver.optimisation.backends import clarabel_
from graspopt.solver.results.compiled import build
from graspopt.solver.results.solve import solve

from .timing import clear_caches

SCENE, OBJECT, RATE = "graspopt:allegro-power", "ball", 100.0


def run(seconds: float = 2.0) -> dict[str, Any]:
    """Medians [s] of the four timings over ``seconds`` of control, and the grasp's size.

    The steps are timed in the user's loop alone (``ctl``, then ``mj_step``). The states they saw
    come from the same run made again: simulation and controller are deterministic, and copying
    a state between the timed steps would time the copy's traffic through the caches too."""
    ctl, _ = _controlled(seconds, keep=False)
    again, states = _controlled(seconds, keep=True)
    if [s.squeeze for s in again.record] != [s.squeeze for s in ctl.record]:
        raise RuntimeError("the control run did not repeat: its states are not the timed steps'")
    model = again.model
    specs, read = _timed_each(lambda d: again.spec_now(model, d), states)
    _, solved = _timed_each(_cold_solve, specs)
    programs = [_program(s) for s in specs]
    cold, warm = clarabel_.settings(False), clarabel_.settings(True)
    _, bare = _timed_each(lambda p: clarabel.DefaultSolver(*p, cold).solve(), programs)
    ready = [(clarabel.DefaultSolver(*p, warm), p) for p in programs]
    _, bare_update = _timed_each(lambda s: (s[0].update(q=s[1][1], b=s[1][3]), s[0].solve()), ready)
    spec, steps = specs[-1], ctl.record
    return {
        "case": "allegro-power", "contacts": len(spec.contacts), "joints": len(spec.matrices.J[0]),
        "step": _median(steps), "reused": _median([s for s in steps if not s.relinearised]),
        "fresh": _median([s for s in steps if s.relinearised]),
        "relinearised": sum(s.relinearised for s in steps) / len(steps),
        "read": read, "solve": solved, "bare": bare, "bare_update": bare_update,
    }  # fmt: skip


def _controlled(seconds: float, keep: bool) -> tuple[GraspController, list[mujoco.MjData]]:
    """A gentle controller run for ``seconds`` from the settled grasp, and (``keep``) a copy of
    the state each control step saw."""
    model, data = initial_state(SCENE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the grasp creeps; the bridge's tests hold the warning
        settle(model, data, OBJECT)
    ctl = GraspController(model, data, OBJECT, rate=RATE)
    states: list[mujoco.MjData] = []
    every = round(1.0 / (RATE * model.opt.timestep))  # simulation steps per control step
    for step in range(round(seconds / model.opt.timestep)):
        if keep and step % every == 0:
            states.append(_copy(model, data))
        ctl(model, data)
        mujoco.mj_step(model, data)
    return ctl, states


def table(row: dict[str, Any]) -> str:
    """The timings in ms, each with its ratio to bare Clarabel's set-up and solve, and the share of
    steps that read the geometry afresh."""
    head = f"{row['case']} ({row['contacts']} contacts, {row['joints']} joints), median ms:"
    timed = ("step", "reused", "fresh", "read", "solve", "bare", "bare_update")
    cells = [f"{m} {row[m] * 1e3:.2f} ({row[m] / row['bare']:.1f}x)" for m in timed if row[m] == row[m]]
    return head + " " + ", ".join(cells) + f"; {row['relinearised']:.0%} of the steps relinearised"


def _median(steps: list[Any]) -> float:
    """The median of the steps' own times [s] (NaN: none)."""
    return statistics.median(s.seconds for s in steps) if steps else float("nan")


def _copy(model: mujoco.MjModel, data: mujoco.MjData) -> mujoco.MjData:
    out = mujoco.MjData(model)
    mujoco.mj_copyData(out, model, data)
    mujoco.mj_forward(model, out)
    return out


def _program(spec: Any) -> tuple[Any, ...]:
    """The step's program in Clarabel's form, its data at the step's parameters (as the solve
    states it)."""
    s = parse_spec(spec)
    g = grasp_of(s)
    c = build(g)
    parametric = c.clarabel.parametric
    q, b, _ = parametric.data_at(c.theta(g.load, g.current_forces))
    return clarabel_.clarabel_data(dataclasses.replace(parametric.program, q=q, b=b))


def _cold_solve(spec: Any) -> Any:
    clear_caches()
    return solve(spec)


def _timed_each(fn: Any, items: list[Any]) -> tuple[list[Any], float]:
    """``fn`` of each item, and the median time of one call [s]."""
    out, times = [], []
    for item in items:
        t = time.perf_counter()
        out.append(fn(item))
        times.append(time.perf_counter() - t)
    return out, statistics.median(times)
