"""A grasp's cone program, its rows written in one compiled call.

solver/kernels/parametric.pyx writes the rows straight from the grasp's matrices, each labelled
with the limit it states; this module gives it the numeric grasp's limits and objective, adds the
fiber's columns where a displacement is bounded, and turns the cones into pyramids where asked.
Every program graspopt solves is these rows: the compiled grasp's, the capacity's and the
preload design's (parametric), a one-off solve's, the diagnosis's and the minimum friction's
(:func:`stated`, at the grasp's load), and those :mod:`.program` makes from them. What the rows
mean is stated in :mod:`.problem`; the same rows written from that statement, term by term, are
the test oracle (tests/reference_program.py, tests/test_assembly.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..kernels import parametric as kernel
from ..kernels.records import ROW_KINDS, ContactRows, LimitRows, ObjectiveRows
from ..kinematics.grasp import Grasp
from ..kinematics.matrices import transmits
from ..linalg import Array
from ..subspaces.decomposition import Decomposition
from .cone import ConeProgram, ParametricProgram
from .least_motion import FiberRows
from .problem import GraspProblem, fiber_width, problem_of, subspace_basis, theta_of
from .program import pyramids

#: The kernel's code of each objective (``min_force`` by its norm).
OBJECTIVE_CODE = {"max_margin": 0, "normal_sum": 1, "squared": 2, "min_effort": 3, "min_change": 4}

#: The labels of the rows that bound a displacement, which the fiber's ``z`` moves: each with the
#: rows of ``(N; X)`` (the fiber's joint motions, then the object's) it takes, and its side's sign.
_ALONG = {
    kind: (rows, 1.0 if kind.endswith("_max") else -1.0)
    for kind, rows in (
        ("joint_displacement_max", 0),
        ("joint_displacement_min", 0),
        ("joint_position_max", 0),
        ("joint_position_min", 0),
        ("object_translation_max", 1),
        ("object_translation_min", 1),
        ("object_rotation_max", 2),
        ("object_rotation_min", 2),
    )
}


def parametric_of(
    g: Grasp,
    d: Decomposition,
    subspace: str = "active",
    objective: tuple[str, float] | None = None,
    friction: float = 1.0,
) -> ParametricProgram:
    """The parametric program of a grasp over ``subspace`` (see :func:`.problem.problem_of`),
    its variables ``(y, z)`` where a displacement is bounded (:func:`.problem.fiber_width`).
    ``objective``: ``(kind, margin [N])`` instead of the grasp's, ``kind`` ``max_margin``,
    ``min_change`` (which states the margins ``≥ margin`` and the limits alone) or ``normal_sum``
    (the least squeeze, whose objective row the preload design reads); ``friction``: a
    scale ``κ`` of every μ (the soft fingers' μ/γ kept: docs/quality.md, minimum friction). Its
    program's ``row_labels`` name each row's limit."""
    basis = subspace_basis(d, subspace)
    moves = None  # Δq and Δu per basis coordinate; a designable basis's preload moves nothing
    if subspace != "internal":
        moves = (_padded(d.active_to_joints, basis), _padded(d.active_to_object, basis))
    kind, margin = objective if objective is not None else (g.goal.code, g.goal.margin)
    rows = kernel.parametric(
        np.ascontiguousarray(basis),
        _contacts(d, friction),
        np.ascontiguousarray(d.matrices.J),
        moves,
        ObjectiveRows(OBJECTIVE_CODE[kind], margin, d.e if subspace == "designable" else basis.shape[1]),
        _limits(g),
    )
    e = rows.q0.shape[0] - (1 if rows.margin_index is not None else 0)
    kinds, index, row = rows.labels.T.tolist()
    labels = tuple(zip([ROW_KINDS[k] for k in kinds], index, row, strict=True))
    program = ConeProgram(
        rows.P, rows.q0, rows.A, rows.b0, tuple(rows.cones), e, 0.0, rows.margin_index, row_labels=labels
    )
    out = ParametricProgram(program, rows.A_theta, rows.P_theta, rows.q_theta, rows.P_theta_theta)
    r = fiber_width(g, d, subspace)
    out = along_fiber(out, d, r) if r else out
    return out if g.facets is None else pyramids(out, g.facets)


def stated(
    g: Grasp, d: Decomposition, subspace: str = "active", objective: tuple[str, float] | None = None
) -> GraspProblem:
    """The problem of a grasp at its load and current forces (:func:`.problem.problem_of`,
    ``objective`` as in :func:`parametric_of`), with its program: these rows at its ``θ``."""
    problem = problem_of(g, d, subspace)
    if objective is not None:
        problem = replace(problem, kind=objective[0], margin=objective[1])
    rows = parametric_of(g, d, subspace, objective).at(*theta_of(d, subspace, g.load, g.current_forces))
    return replace(problem, program=rows, source=(g, d, subspace))


def _padded(m: Array, basis: Array) -> Array:
    """``m`` (k, e) with a zero column for each coordinate of ``basis`` beyond the first e."""
    extra = basis.shape[1] - m.shape[1]
    return np.ascontiguousarray(np.hstack([m, np.zeros((len(m), extra))]) if extra else m)


def _contacts(d: Decomposition, friction: float = 1.0) -> ContactRows:
    m = d.matrices
    return ContactRows(
        np.ascontiguousarray(m.wrench_map),
        np.ascontiguousarray(m.tangents),
        np.ascontiguousarray(m.normals),
        transmits(m.models),
        np.array([b.start for b in m.blocks], dtype=np.intc),
        friction * m.friction,
        m.torsion,
    )


def _limits(g: Grasp) -> LimitRows:
    lim = g.bounds
    return LimitRows(
        lim.normal_force[0],
        np.nan if np.isinf(lim.normal_force[1]) else lim.normal_force[1],
        lim.joint_torque,
        lim.joint_displacement,
        lim.joint_position,
        np.nan if lim.translation is None else lim.translation,
        np.nan if lim.rotation is None else lim.rotation,
    )


def along_fiber(p: ParametricProgram, d: Decomposition, r: int) -> ParametricProgram:
    """``p`` over ``(y, z, [s])``: the fiber's ``r`` coordinates ``z`` move the joints by ``N z``
    and the object by ``X z`` (docs/method.md, the joint displacements), so they enter the
    displacement boxes' rows alone, and no objective."""
    prog = p.program
    e, n = prog.n_y, len(prog.q)
    maps = (d.fiber, d.fiber_to_object[:3], d.fiber_to_object[3:])
    A_z = np.zeros((prog.A.shape[0], r))
    for i, (kind, _, j) in enumerate(prog.row_labels):
        along = _ALONG.get(kind)
        if along is not None:  # the row of upper − f ≥ 0 is stored as +f, f − lower ≥ 0 as −f
            A_z[i] = along[1] * maps[along[0]][j]
    keep = np.r_[0:e, e + r : n + r]  # the new program's columns that are p's, in order
    q, P_t = np.zeros(n + r), np.zeros((n + r, p.P_t.shape[1]))
    q[keep], P_t[keep] = prog.q, p.P_t
    P = None
    if prog.P is not None:
        P = np.zeros((n + r, n + r))
        P[np.ix_(keep, keep)] = prog.P
    A = np.hstack([prog.A[:, :e], A_z, prog.A[:, e:]])
    margin = None if prog.margin_index is None else prog.margin_index + r
    program = ConeProgram(P, q, A, prog.b, prog.cones, e + r, prog.offset, margin, row_labels=prog.row_labels)
    return ParametricProgram(program, p.A_t, P_t, p.q_t, p.P_tt)


def fiber_rows_of(p: ParametricProgram, r: int) -> FiberRows:
    """The displacement boxes of ``p`` (over ``(y, z, …)``, before any change of coordinates) as
    the least-motion QP takes them (:class:`.least_motion.FiberRows`): ``g − F_z z ≥ 0`` with
    ``g = b − (A_y, A_θ)·(y, θ)``."""
    prog = p.program
    free = prog.n_y - r
    moves = [i for i, (kind, _, _) in enumerate(prog.row_labels) if kind in _ALONG]
    A = prog.A[moves]
    F_x = np.hstack([A[:, :free], p.A_t[moves]])
    return FiberRows(np.ascontiguousarray(F_x), np.ascontiguousarray(A[:, free : free + r]), prog.b[moves], free)
