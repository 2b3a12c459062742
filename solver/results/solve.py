"""``solve``: the best contact forces the joints can reach, and how to reach them (docs/method.md, docs/results.md)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..kinematics.grasp import Goal, Grasp, grasp_of
from ..linalg import Array
from ..model.errors import numerical_failures
from ..model.spec import GraspSpec
from ..optimisation.assembly import stated
from ..optimisation.backends import Solution, backend
from ..optimisation.diagnosis import diagnose, equilibrium_entry
from ..optimisation.problem import GraspProblem
from ..optimisation.program import relaxed
from .compiled import CompiledGrasp, compiled_of
from .frames import add_contact_frames, check_frame
from .gradients import gradients
from .messages import check_the_spec, message, outside_linear_model, unbounded_margin
from .prepared import Prepared, prepare

#: A margin this far below zero [N] is round-off of a grasp at the edge of its cones.
HOLD_TOLERANCE = 1e-7


class Call(NamedTuple):
    """One solve's load and current forces where they are not the spec's own (the compiled
    handle's; a named tuple: made on every call of a control loop, it costs a fifth of a dataclass)."""

    wrench: Array  # (6,) [N, N·m]
    forces: Array | None  # the current t [N, N·m]; None: none


def _optimise(
    at: Callable[[], Grasp], solver: str, compiled: CompiledGrasp, theta: Array, y0: Array
) -> tuple[Solution, Array, list[dict[str, Any]]]:
    """Run the backend; when the limits cannot hold, diagnose and solve the widened problem.

    Clarabel runs on the compiled program (only ``q`` and ``b`` change); the other
    backends, the diagnosis and the widened problem state the problem afresh, from ``at()``
    (the numeric grasp at this call's load and forces).
    """
    d, subspace = compiled.decomposition, compiled.subspace
    problem = None if solver == "clarabel" else stated(at(), d, subspace)
    sol = compiled.clarabel.solve(theta) if problem is None else backend(solver)(problem)
    if sol.status == "optimal" and sol.y is not None:
        return sol, sol.y, []
    if sol.status == "unbounded":
        return sol, y0, []
    # infeasible, or a numerical failure that may be an uncertified infeasibility:
    # the violation program (a well-posed LP) tells which limits block
    problem = problem or stated(at(), d, subspace)
    slack, report = diagnose(problem)
    # the objective and solver fields then describe the widened problem's solve
    best = backend(solver)(relaxed(problem, slack))
    if best.status == "solver_error" and solver == "clarabel":
        # a feasible program Clarabel stalls on, with every retry (backends/clarabel_.py answered):
        # seen on min_effort over every internal force of bonded contacts, whose optimal set is a
        # whole subspace; cvxpy states the same problem in its own form, which it solves
        best = backend("cvxpy")(relaxed(problem, slack))
    if not report:  # every widening is round-off: the grasp sits on its limits, and that is allowed
        return (best, best.y, []) if best.status == "optimal" and best.y is not None else (sol, y0, [])
    if best.y is None:
        return dataclasses.replace(sol, status="infeasible"), y0, report
    return dataclasses.replace(best, status="infeasible"), best.y, report


def _with_fiber(
    compiled: CompiledGrasp, y: Array, y0: Array, t0: Array, u_w: Array, feasible: bool
) -> tuple[Array, Array]:
    """``(y, y0)`` as the read-out takes them: with the fiber's ``z`` after ``y`` (the least-norm
    one within the bounds, for a feasible answer; :mod:`.least_motion`) and zeros after ``y0``."""
    rows = compiled.fiber
    if rows is None:
        return y, y0
    r = compiled.fiber_width
    if len(y) == len(y0):  # no solution of the program: the current state, no motion along the fiber
        return np.concatenate([y, np.zeros(r)]), np.concatenate([y0, np.zeros(r)])
    return (rows.settled(y, t0, y0, u_w) if feasible else y), np.concatenate([y0, np.zeros(r)])


class _Answer(NamedTuple):
    """One solve before it is written out: the backend's solution, the limits that block, the
    read-out, the status, the load's unbalanced part (a list of 6, zeros when it balances), and
    the solution ``y`` (the fiber's ``z`` after it) with the current state's ``y0``."""

    sol: Solution
    report: list[dict[str, Any]]
    reading: Any  # a Reading, or read_arrays' (t, Δq, margin)
    status: str
    off: list[float]
    y: Array
    y0: Array
    theta: Array  # the program's parameters (t0, y0, u_w) at this call


def _answer(g: Grasp, compiled: CompiledGrasp, call: Call, arrays: bool = False) -> _Answer:
    """Optimise and read the solution off: the part :func:`_result` and :func:`solve_arrays_compiled`
    share (``arrays``: read as ``Readout.read_arrays``, the same numbers without the result's dicts)."""
    d, w = compiled.decomposition, call.wrench
    theta = compiled.theta(w, call.forces)
    l, e = len(d.E), len(theta) - len(d.E) - 6  # θ = (t0, y0, u_w), read as views
    t0, y0, u_w = theta[:l], theta[l : l + e], theta[l + e :]
    sol, y, report = _optimise(lambda: g.at(w, call.forces), g.solver, compiled, theta, y0)
    y, y0_read = _with_fiber(compiled, y, y0, t0, u_w, feasible=sol.status == "optimal" and not report)
    unbalanced = d.unbalanced_load(w)
    off = unbalanced.tolist()  # any() on the list: numpy's any() on 6 numbers costs more than the list
    status = sol.status
    if any(off):  # reported, not projected away: no contact force can hold it
        status = "unbalanced"
        report = [equilibrium_entry(unbalanced, d.unresisted)]
    read = compiled.readout.read_arrays if arrays else compiled.readout.read
    return _Answer(sol, report, read(y, y0_read, t0, w, u_w), status, off, y, y0, theta)


def _result(
    g: Grasp,
    compiled: CompiledGrasp,
    bases: bool,
    call: Call | None,
    frame: str,
    unbounded: Goal | None = None,
    derivative: GraspSpec | None = None,
) -> dict[str, Any]:
    """The result of one solve of ``g`` (``unbounded``: the objective whose margin grows without
    bound, of which this solve, the least squeeze, is the representative answer; ``derivative``:
    the spec to add the ``gradients`` block of, by its fields)."""
    d = compiled.decomposition
    call = call or Call(g.load, g.current_forces)
    sol, report, r, status, off, y, y0, theta = _answer(g, compiled, call)
    contacts, margin, weakest = r.contacts, r.margin, r.weakest
    if status == "unbalanced":  # then no margin means anything: none is shown
        for c in contacts:
            c["margin"] = None
        margin, weakest = None, []
    holds = status == "optimal" and (margin is None or margin >= -HOLD_TOLERANCE)
    if frame == "contact":
        add_contact_frames(contacts, d.matrices.normals, d.matrices.tangents, d.matrices.length_scale)
    dq, du = r.joint_displacement, r.object_displacement
    valid = compiled.validity.report(r.largest)
    said = message(status, holds, margin, weakest, report)
    objective = {"kind": g.goal.kind, "value": None if status == "unbalanced" else sol.value}
    if unbounded is not None and status == "optimal":
        squeeze = sum(c["normal_force"] for c in contacts)
        said = unbounded_margin(squeeze, g.goal.margin)
        status, objective = "unbounded", {"kind": unbounded.kind, "value": None}
    if valid["linear_model_ok"] is False:
        lim = g.bounds
        small = dq is not None and compiled.validity.set_points_small(dq, d.matrices.prismatic)
        bounded = lim.joint_displacement is not None, lim.translation is not None or lim.rotation is not None
        said = outside_linear_model(valid, bounded[0], small, bounded[1]) + said
    if compiled.checks:
        said = check_the_spec(compiled.checks) + said
    out = {
        "name": g.name,
        "status": status,
        "holds": holds,
        "margin": margin,
        "weakest_contact": weakest[0] if weakest else None,
        "weakest_contacts": weakest,
        "slips_first": None if holds or margin is None or margin >= 0 else weakest[0],
        "message": said,
        "checks": [dict(c) for c in compiled.checks],
        "infeasibility": report,
        "validity": valid,
        "analysis": compiled.analysis.block(off, bases),
        "t": r.t,
        "parts": {"load": r.load, "active": r.active, "preload": r.preload},
        "y": y[: len(y0)].tolist(),
        "y0": y0.tolist(),
        "contacts": contacts,
        "joint_displacement": dq,
        "joint_motion": r.joint_motion,
        "object_displacement": du,
        "object_displacement_parts": None if du is None else {"load": r.object_load, "active": r.object_active},
        "joint_torques": r.torques,
        "objective": objective,
        "solver": {
            "backend": sol.backend,
            "status": sol.raw_status,
            "iterations": sol.iterations,
            "solve_time_s": sol.solve_time,
        },
    }
    if derivative is not None:
        why_not = _not_differentiable(g.solver, status, report, unbounded is not None)

        def problem() -> GraspProblem:
            return stated(g.at(call.wrench, call.forces), d, compiled.subspace)

        out["gradients"] = gradients(derivative, compiled, sol, theta, call.forces, problem, why_not)
    return out


def _not_differentiable(solver: str, status: str, report: list[dict[str, Any]], unbounded: bool) -> str | None:
    """Why a solve's value has no derivative before its multipliers are read (None: read them)."""
    if solver != "clarabel":
        return "gradients come from Clarabel's multipliers: solver clarabel"
    if unbounded:
        return "the margin grows without bound: there is no value to differentiate"
    if status == "unbalanced":
        return "the load is unbalanced: there is no margin to differentiate"
    if status == "infeasible" or report:
        return "there is no optimum: the limits cannot all hold (infeasible)"
    return None if status == "optimal" else f"there is no optimum ({status})"


class Arrays(NamedTuple):
    """A control loop's answer (``CompiledHandle.solve_arrays``): arrays and scalars, no dicts.

    ``t`` (l) [N, N·m] and ``joint_displacement`` (q) [rad or m] as in the result (``Δq`` None
    without one: the internal subspace); ``margin`` the grasp's [N] (None: no contact has one, or
    the load is unbalanced); ``status`` and ``holds`` as the result's."""

    t: Array
    joint_displacement: Array | None
    margin: float | None
    status: str
    holds: bool


def solve_arrays_compiled(g: Grasp, compiled: CompiledGrasp, call: Call) -> Arrays:
    """What :func:`_result` gives of ``t``, ``Δq``, the margin and the status, with none of the
    rest: no contact entries' dicts, no validity report, no message."""
    answer = _answer(g, compiled, call, arrays=True)
    if answer.status == "unbounded" and g.goal.kind == "max_margin":  # as solve(): the least squeeze
        least = _least_squeeze_of(g)
        answer = _answer(least, compiled_of(least, compiled.subspace), call, arrays=True)
        if answer.status == "optimal":
            t, dq, margin = answer.reading
            return Arrays(t, dq, margin, "unbounded", True)
    (t, dq, margin), status = answer.reading, answer.status
    if status == "unbalanced":
        margin = None
    holds = status == "optimal" and (margin is None or margin >= -HOLD_TOLERANCE)
    return Arrays(t, dq, margin, status, holds)


def solve(
    spec: GraspSpec | dict[str, Any] | str | bytes | Prepared,
    subspace: str = "active",
    bases: bool = False,
    frame: str = "world",
    gradients: bool = False,
) -> dict[str, Any]:
    """Optimise the contact forces of a grasp over its active internal forces.

    Parameters
    ----------
    spec
        A grasp spec (dict, JSON text or :class:`GraspSpec`), or one read already by
        :func:`~.prepared.prepare` (a caller that validates its own way: a service's request).
    subspace
        ``"active"`` (default: only what the joints control moves, the preload
        is held) or ``"internal"`` (every internal force moves: what an
        analysis that ignores the hand's defectivity would promise; no ``Δq``).
    bases
        Include ``analysis.E`` and ``analysis.P`` (l × e and l × p: they grow as
        l², and most callers need the forces, not the bases); null otherwise.
    frame
        ``"world"`` (default) or ``"contact"``: each contact also carries its force and
        moment in its own frame, normal and two tangents (``contact_frame``).
    gradients
        Add the ``gradients`` block: the derivative of ``objective.value`` with respect to the
        load, the current forces and the grasp's numbers (docs/results.md, gradients).

    Returns
    -------
    The result of docs/results.md as a JSON-ready dict.

    Raises
    ------
    SpecError
        A malformed spec, naming the field.
    SolverNotFound, SolverError
        The backend is missing, or failed for reasons not of the grasp.
    """
    start = time.perf_counter()
    s, known = prepare(spec)
    if subspace not in ("active", "internal"):
        raise ValueError(f"subspace must be 'active' or 'internal', got {subspace!r}")
    check_frame(frame)
    with numerical_failures():
        g = grasp_of(s, known)
        compiled = compiled_of(g, subspace, known)
    return solve_compiled(g, compiled, bases, start, frame=frame, gradients=s if gradients else None)


def solve_compiled(
    g: Grasp,
    compiled: CompiledGrasp,
    bases: bool,
    start: float,
    call: Call | None = None,
    frame: str = "world",
    gradients: GraspSpec | None = None,
) -> dict[str, Any]:
    """:func:`solve` of a numeric grasp whose compiled grasp is at hand (``start``: its clock [s];
    ``call``: this solve's load and forces, when not the grasp's own; ``gradients``: the spec ``g``
    is of, to add the gradients block by its fields; None: none)."""
    with numerical_failures():
        result = _result(g, compiled, bases, call, frame, derivative=gradients)
        if result["status"] == "unbounded" and g.goal.kind == "max_margin":
            least = _least_squeeze_of(g)
            result = _result(least, compiled_of(least, compiled.subspace), bases, call, frame, g.goal, gradients)
    result["solver"]["total_time_s"] = time.perf_counter() - start
    return result


def _least_squeeze_of(g: Grasp) -> Grasp:
    """The answer to a max_margin whose margin grows without bound (squeezing harder always adds
    margin, nothing caps the forces) is a stated representative: the grasp of the least squeeze
    Σ f_n that keeps every margin ≥ the required one, this one."""
    goal = Goal("min_force", "normal_sum", g.goal.margin, None)
    return dataclasses.replace(g, goal=goal, program=f"{g.program}\0{goal.kind} {goal.norm} {goal.margin!r}")
