"""The cone programs of a grasp written from their statement, term by term: the oracle that
solver/optimisation/assembly.py's kernel rows and solver/optimisation/program.py's programs made
from them are tested against (tests/test_assembly.py).

Each contact's terms and each box come from :func:`statement_of` (solver/optimisation/statement.py:
every quantity an affine function of ``y``); the rows are written here one limit at a time, in the
order the kernel writes them, with the same labels. This was graspopt's own assembly before the
kernel wrote every program.
"""

from __future__ import annotations

import numpy as np
from graspopt.solver.linalg import Array, Mask
from graspopt.solver.optimisation.cone import ConeProgram, ParametricProgram
from graspopt.solver.optimisation.least_motion import FiberRows
from graspopt.solver.optimisation.statement import Affine, Statement

#: Boxes that bound a displacement (and so involve z); torques do not depend on z.
MOVES = ("joint_displacement", "joint_position", "object_translation", "object_rotation")


class _Rows:
    """Collects constraint rows ``b − A x`` by cone, over ``n`` variables."""

    def __init__(self, n: int):
        self.n = n
        self.A: list[Array] = []
        self.b: list[Array] = []
        self.cones: list[tuple[str, int]] = []
        self.labels: list[tuple[str, int, int]] = []

    def add(self, kind: str, a: Array, c: Array, label: tuple[str, int, int] = ("", -1, 0)) -> None:
        """Require ``a @ x + c ∈ cone`` (``a`` (k, n), ``c`` (k,)); ``label`` names the limit,
        ``(kind, contact or box index, row)`` as in :attr:`ConeProgram.slack_labels`."""
        c = np.atleast_1d(c)
        self.block(np.atleast_2d(a), c, [(kind, len(c))], [label] * len(c))

    def block(self, a: Array, c: Array, cones: list[tuple[str, int]], labels: list[tuple[str, int, int]]) -> None:
        """Rows already stacked: ``a`` (k, n) and ``c`` (k,) in ``cones`` (in order), one label a row."""
        self.A.append(-a)
        self.b.append(c)
        self.labels.extend(labels)
        for kind, k in cones:
            if kind == "nonneg" and self.cones and self.cones[-1][0] == "nonneg":
                self.cones[-1] = ("nonneg", self.cones[-1][1] + k)
            else:
                self.cones.append((kind, k))

    def arrays(self) -> tuple[Array, Array, tuple[tuple[str, int], ...]]:
        if not self.A:
            return np.zeros((0, self.n)), np.zeros(0), ()
        return np.vstack(self.A), np.concatenate(self.b), tuple(self.cones)


def _lift(f: Affine, n: int, extra: dict[int, float] | None = None) -> tuple[Array, Array]:
    """An affine function of ``y`` as one over ``x`` (``extra``: coefficients on other variables)."""
    a = f.a if f.a.ndim == 2 else f.a[None, :]
    out = np.zeros((a.shape[0], n))
    out[:, : a.shape[1]] = a
    for j, v in (extra or {}).items():
        out[:, j] = v
    return out, np.atleast_1d(np.asarray(f.c, dtype=float))


def _facet_directions(m: int) -> Array:
    """Unit normals of the facets of a regular m-gon with a vertex on o1."""
    th = (2 * np.arange(m) + 1) * np.pi / m
    return np.stack([np.cos(th), np.sin(th)], axis=1)


def _friction(rows: _Rows, p: Statement, n: int, s_const: float, s_var: dict[int, float]) -> None:
    """``margin_i ≥ s`` per contact, with ``s = s_const + Σ_j s_var[j] x_j``."""
    if p.pyramid_facets is not None:
        _pyramids(rows, p, n, s_const, s_var)
        return
    # every contact's rows written into one block: its cone is (μ f_n − s, cone terms) ∈ SOC,
    # or f_n − s ≥ 0 for a frictionless contact
    terms = [(i, c) for i, c in enumerate(p.contacts) if c.has_margin]
    sizes = [1 if c.model == "frictionless" else 1 + len(c.cone.c) for _, c in terms]
    a, k = np.zeros((sum(sizes), n)), np.zeros(sum(sizes))
    cones, labels, r, w = [], [], 0, p.width
    for (i, c), size in zip(terms, sizes, strict=True):
        mu = 1.0 if c.model == "frictionless" else c.friction
        a[r, :w], k[r] = mu * c.normal.a, mu * c.normal.c - s_const
        for j, v in s_var.items():
            a[r, j] = -v
        if size > 1:
            a[r + 1 : r + size, :w], k[r + 1 : r + size] = c.cone.a, c.cone.c
        cones.append(("nonneg" if c.model == "frictionless" else "soc", size))
        labels += [("margin", i, 0)] * size
        r += size
    rows.block(a, k, cones, labels)


def _pyramids(rows: _Rows, p: Statement, n: int, s_const: float, s_var: dict[int, float]) -> None:
    """:func:`_friction` with each cone's inscribed polytope: the gauge of the m-gon on
    ``(f·o1, f·o2)``, plus ``|(μ/γ) m_n|`` for a soft finger."""
    assert p.pyramid_facets is not None
    s_coef = {j: -v for j, v in s_var.items()}
    m = p.pyramid_facets
    cos = np.cos(np.pi / m)
    d = _facet_directions(m)
    for i, c in enumerate(p.contacts):
        if not c.has_margin:
            continue
        label = ("margin", i, 0)
        if c.model == "frictionless":
            a, k = _lift(Affine(c.normal.a, c.normal.c - s_const), n, s_coef)
            rows.add("nonneg", a, k, label)
            continue
        ra, rc = _lift(Affine(c.friction * c.normal.a, c.friction * c.normal.c - s_const), n, s_coef)
        ua, uc = _lift(c.cone, n)
        tan_a, tan_c = d @ ua[:2], d @ uc[:2]
        signs = [0.0] if c.model == "hard_finger" else [1.0, -1.0]
        for sg in signs:
            tw_a = sg * cos * ua[2] if sg else 0.0
            tw_c = sg * cos * uc[2] if sg else 0.0
            rows.add("nonneg", cos * ra - tan_a - tw_a, cos * rc - tan_c - tw_c, label)


def _pairs(a: Array, c_first: Array, c_second: Array, first: Mask, second: Mask) -> tuple[Array, Array, Mask]:
    """Rows ``−a_j x + c_first_j ≥ 0`` then ``a_j x + c_second_j ≥ 0`` for each j, interleaved in
    the order the limits are listed, and which of them to keep."""
    rows = np.stack([-a, a], axis=1).reshape(2 * len(a), a.shape[1])
    return rows, np.stack([c_first, c_second], axis=1).ravel(), np.stack([first, second], axis=1).ravel()


def _limits(rows: _Rows, p: Statement, n: int, slack_vars: list[tuple[str, int, int]] | None) -> None:
    """Normal-force and box limits, widened by ``p.slack``; with ``slack_vars``, each
    limit row gets its own fresh slack variable (the violation program), labelled
    ``(kind, contact or box index, row)``."""
    sl = p.slack

    def add(a: Array, c: Array, keep: Mask, labels: list[tuple[str, int, int]]) -> None:
        a, c = a[keep], c[keep]
        labels = [label for label, k in zip(labels, keep.tolist(), strict=True) if k]
        if slack_vars is not None:
            a[np.arange(len(c)), p.width + len(slack_vars) + np.arange(len(c))] = 1.0
            slack_vars.extend(labels)
        rows.block(a, c, [("nonneg", len(c))], labels)

    if p.contacts:  # f_max − f_n ≥ 0 and f_n − f_min ≥ 0, contact by contact (min listed first)
        a, k = _lift(Affine(np.array([c.normal.a for c in p.contacts]), np.array([c.normal.c for c in p.contacts])), n)
        count = len(p.contacts)
        lower, upper = (sl.lower, sl.upper) if sl else (np.zeros(count), np.zeros(count))
        f_max = p.f_max if p.f_max is not None else 0.0
        bonded = np.array([c.model == "complete" for c in p.contacts])
        a2, c2, keep = _pairs(-a, k - p.f_min + lower, f_max - k + upper, ~bonded, np.full(count, p.f_max is not None))
        labels = [(kind, i, 0) for i in range(count) for kind in ("normal_force_min", "normal_force_max")]
        add(a2, c2, keep, labels)
    for b, box in enumerate(p.boxes):
        a, k = _lift(box.f, n)
        lower = box.lower - (sl.boxes[b][0] if sl else 0.0)
        upper = box.upper + (sl.boxes[b][1] if sl else 0.0)
        a2, c2, keep = _pairs(a, upper - k, k - lower, np.isfinite(upper), np.isfinite(lower))
        labels = [(f"{box.kind}_{side}", b, j) for j in range(len(k)) for side in ("max", "min")]
        add(a2, c2, keep, labels)


def _objective(p: Statement, n: int) -> tuple[Array | None, Array, float]:
    """``(P, q, offset)`` of the objective over ``x = (y, …)``."""
    q = np.zeros(n)
    w = p.width
    if p.maximises_margin:
        q[w] = -1.0
        return None, q, 0.0
    if p.kind == "min_force" and p.norm == "normal_sum":
        q[:w] = sum((c.normal.a for c in p.contacts), np.zeros(w))
        return None, q, float(sum(c.normal.c for c in p.contacts))
    if p.kind == "min_force":
        M, r = p.t.a, p.t.c
    elif p.kind == "min_effort":
        M, r = p.torque.a, p.torque.c
    else:  # min_change, and max_margin with no contact that has a margin
        M, r = p.change.a, p.change.c
    P = np.zeros((n, n))
    P[:w, :w] = 2.0 * M.T @ M
    q[:w] = 2.0 * M.T @ r
    return P, q, float(r @ r)


def cone_program(p: Statement) -> ConeProgram:
    """The optimisation program of ``p`` (its objective, margins and limits)."""
    w = p.width
    n = w + (1 if p.maximises_margin else 0)
    rows = _Rows(n)
    if p.maximises_margin:
        _friction(rows, p, n, 0.0, {w: 1.0})
    else:
        _friction(rows, p, n, p.margin - (p.slack.margin if p.slack else 0.0), {})
    _limits(rows, p, n, None)
    A, b, cones = rows.arrays()
    P, q, offset = _objective(p, n)
    return ConeProgram(P, q, A, b, cones, w, offset, w if p.maximises_margin else None, row_labels=tuple(rows.labels))


def violation_program(p: Statement) -> ConeProgram:
    """Least total widening of the limits (and of a required margin) that makes ``p`` feasible.

    Each limit row ``g(y) ≥ 0`` becomes ``g(y) + v ≥ 0, v ≥ 0``; minimise ``Σ v``
    ([N] for forces, [N·m] or [N] for torques). When the objective is not
    ``max_margin`` the required margin gets a slack too (the last variable).
    """
    n_limits = _count_limits(p)
    margin_slack = not p.maximises_margin and bool(p.margin_contacts)
    n = p.width + n_limits + (1 if margin_slack else 0)
    rows = _Rows(n)
    labels: list[tuple[str, int, int]] = []
    _limits(rows, p, n, labels)
    if margin_slack:
        _friction(rows, p, n, p.margin, {n - 1: -1.0})  # margin_i ≥ m − v_m
        labels.append(("margin", -1, 0))
    for j in range(p.width, n):
        unit = np.zeros((1, n))
        unit[0, j] = 1.0
        rows.add("nonneg", unit, np.zeros(1))
    A, b, cones = rows.arrays()
    q = np.zeros(n)
    q[p.width :] = 1.0
    return ConeProgram(None, q, A, b, cones, n, slack_labels=tuple(labels))


def _count_limits(p: Statement) -> int:
    n = sum(1 for c in p.contacts if c.model != "complete")
    n += len(p.contacts) if p.f_max is not None else 0
    return n + sum(int(np.isfinite(b.lower).sum() + np.isfinite(b.upper).sum()) for b in p.boxes)


def parametric_program(p: Statement) -> ParametricProgram:
    """Split the program of a problem stated with ``n_param`` parameter columns."""
    full = cone_program(p)
    e, w = p.e, p.width
    keep = np.r_[0:e, w : len(full.q)]
    P = full.P if full.P is not None else np.zeros((len(full.q), len(full.q)))
    program = ConeProgram(
        P=None if full.P is None else P[np.ix_(keep, keep)],
        q=full.q[keep],
        A=full.A[:, keep],
        b=full.b,
        cones=full.cones,
        n_y=e,
        offset=full.offset,
        margin_index=e if full.margin_index is not None else None,
        row_labels=full.row_labels,
    )
    return ParametricProgram(program, full.A[:, e:w], P[keep, e:w], full.q[e:w], P[e:w, e:w])


def fiber_rows(problem: Statement, r: int) -> FiberRows:
    """The displacement boxes of a problem whose variables end in the fiber's ``r`` coordinates
    (before any parameter columns)."""
    e, width = problem.e, problem.width
    free = e - r
    rows, h = [], []
    for box in problem.boxes:
        if box.kind not in MOVES:
            continue
        for j in range(len(box.lower)):
            a, c = box.f.a[j], box.f.c[j]
            if np.isfinite(box.upper[j]):  # upper − f ≥ 0
                rows.append(-a)
                h.append(box.upper[j] - c)
            if np.isfinite(box.lower[j]):  # f − lower ≥ 0
                rows.append(a)
                h.append(c - box.lower[j])
    A = np.array(rows).reshape(len(rows), width)
    # g − F z ≥ 0 with g = h + A_x x and F = −A_z
    others = np.r_[0:free, e:width]
    return FiberRows(np.ascontiguousarray(-A[:, others]), np.ascontiguousarray(-A[:, free:e]), np.array(h), free)
