"""The programs made from a grasp's labelled cone program, by its rows' labels.

solver/optimisation/assembly.py writes a grasp's rows once, each labelled with the limit it
states (:attr:`.cone.ConeProgram.row_labels`). The other programs are those rows, changed:

``pyramids``           each friction cone replaced by its inscribed polytope
                       (``friction_model: pyramid``, for the linear backends);
``relaxed``            the limits (and a required margin) widened by a :class:`.problem.Slack`:
                       the best reachable grasp once the diagnosis has found how far;
``violation_program``  the least total widening of the limits that admits a solution.

A contact's margin rows are its cone (``μ f_n − s``, then its cone terms), its polytope's
facets (each ``cos(π/m) (μ f_n − s) − …``) or, frictionless, ``f_n − s``: ``s`` enters each row
with the weight :func:`margin_weights` gives.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..linalg import Array
from .cone import ConeProgram, ParametricProgram
from .problem import GraspProblem, Slack


def merged(cones: list[tuple[str, int]]) -> tuple[tuple[str, int], ...]:
    """The cones with consecutive nonnegative orthants merged into one (as Clarabel takes them)."""
    out: list[tuple[str, int]] = []
    for kind, size in cones:
        if kind == "nonneg" and out and out[-1][0] == "nonneg":
            out[-1] = ("nonneg", out[-1][1] + size)
        elif size:
            out.append((kind, size))
    return tuple(out)


def _first(cones: tuple[tuple[str, int], ...], rows: int) -> list[tuple[str, int]]:
    """The cones of the first ``rows`` rows (a cut falls within an orthant)."""
    out: list[tuple[str, int]] = []
    at = 0
    for kind, size in cones:
        if at >= rows:
            break
        assert kind == "nonneg" or at + size <= rows, "a cut through a second-order cone"
        out.append((kind, min(size, rows - at)))
        at += size
    return out


def _facet_directions(m: int) -> Array:
    """Unit normals of the facets of a regular m-gon with a vertex on o1."""
    th = (2 * np.arange(m) + 1) * np.pi / m
    return np.stack([np.cos(th), np.sin(th)], axis=1)


def pyramids(p: ParametricProgram, facets: int) -> ParametricProgram:
    """``p`` with each friction cone ``‖(f·o1, f·o2 [, (μ/γ) m_n])‖ ≤ μ f_n − s`` replaced by the
    ``m = facets`` rows ``cos(π/m) (μ f_n − s) − d_k·(f·o1, f·o2) [∓ cos(π/m) (μ/γ) m_n] ≥ 0``
    (the gauge of the inscribed m-gon, plus ``|(μ/γ) m_n|`` for a soft finger), in its place."""
    prog = p.program
    cos, d = np.cos(np.pi / facets), _facet_directions(facets)
    blocks: list[Array] = []  # the new program's rows as combinations of p's rows
    labels: list[tuple[str, int, int]] = []
    rows, start = len(prog.b), 0
    for kind, size in prog.cones:
        if kind == "nonneg":
            T = np.eye(size, rows, start)
            labels += prog.row_labels[start : start + size]
        else:  # (μ f_n − s, f·o1, f·o2 [, (μ/γ) m_n]): the facets, then a soft finger's again
            signs = (0.0,) if size == 3 else (1.0, -1.0)
            T = np.zeros((facets * len(signs), rows))
            for k, sign in enumerate(signs):
                F = T[k * facets : (k + 1) * facets]
                F[:, start], F[:, start + 1 : start + 3] = cos, -d
                if sign:
                    F[:, start + 3] = -sign * cos
            labels += [prog.row_labels[start]] * len(T)
        blocks.append(T)
        start += size
    T = np.vstack(blocks) if blocks else np.zeros((0, rows))
    program = replace(prog, A=T @ prog.A, b=T @ prog.b, cones=merged([("nonneg", len(T))]), row_labels=tuple(labels))
    return replace(p, program=program, A_t=T @ p.A_t)


def margin_weights(problem: GraspProblem) -> Array:
    """Per row of ``problem.program``, the weight with which the margin ``s`` enters it: 1 on a
    cone's first row and on a frictionless contact's, ``cos(π/m)`` on a polytope's facets, 0
    elsewhere."""
    prog = problem.program
    assert prog is not None
    weights = np.zeros(len(prog.b))
    cos = None if problem.pyramid_facets is None else np.cos(np.pi / problem.pyramid_facets)
    seen: set[int] = set()
    for r, (kind, i, _) in enumerate(prog.row_labels):
        if kind != "margin":
            continue
        if problem.contacts[i].model == "frictionless" or cos is None:
            weights[r] = 0.0 if i in seen else 1.0
        else:
            weights[r] = cos
        seen.add(i)
    return weights


def relaxed(problem: GraspProblem, slack: Slack) -> GraspProblem:
    """``problem`` with its limits widened by ``slack``, its rows' constants and its statement's
    (which the cvxpy backend reads) alike."""
    prog = problem.program
    assert prog is not None and problem.slack is None
    widen = np.zeros(len(prog.b))
    for r, (kind, i, j) in enumerate(prog.row_labels):
        if kind == "normal_force_min":
            widen[r] = slack.lower[i]
        elif kind == "normal_force_max":
            widen[r] = slack.upper[i]
        elif kind != "margin":
            widen[r] = slack.boxes[i][int(kind.endswith("_max"))][j]
    if not problem.maximises_margin:  # the required margin m − slack.margin
        widen += slack.margin * margin_weights(problem)
    return replace(problem, slack=slack, program=replace(prog, b=prog.b + widen))


def violation_program(problem: GraspProblem) -> ConeProgram:
    """Least total widening of the limits (and of a required margin) that makes ``problem`` feasible.

    Each limit row ``g(y) ≥ 0`` becomes ``g(y) + v ≥ 0, v ≥ 0``; minimise ``Σ v``
    ([N] for forces, [N·m] or [N] for torques). When the objective is not
    ``max_margin`` the required margin gets a slack too (the last variable), and the margins'
    rows are kept with it: ``margin_i ≥ m − v_m``.
    """
    prog = problem.program
    assert prog is not None and problem.slack is None
    w = problem.width
    is_margin = np.array([kind == "margin" for kind, _, _ in prog.row_labels], dtype=bool)
    margins = np.flatnonzero(is_margin) if not problem.maximises_margin and problem.margin_contacts else None
    limits = np.flatnonzero(~is_margin)
    k, km = len(limits), 0 if margins is None else len(margins)
    n = w + k + (0 if margins is None else 1)
    A = np.zeros((k + km + n - w, n))
    A[:k, :w], A[:k, w : w + k] = prog.A[limits, :w], -np.eye(k)
    b = np.zeros(len(A))
    b[:k] = prog.b[limits]
    cones = [("nonneg", k)]
    labels = [prog.row_labels[r] for r in limits]
    if margins is not None:
        A[k : k + km, :w], b[k : k + km] = prog.A[margins, :w], prog.b[margins]
        A[k : k + km, n - 1] = -margin_weights(problem)[margins]
        cones += _first(prog.cones, km)  # the margins' rows come first
        labels.append(("margin", -1, 0))
    A[k + km :, w:] = -np.eye(n - w)
    cones.append(("nonneg", n - w))
    q = np.zeros(n)
    q[w:] = 1.0
    return ConeProgram(None, q, A, b, merged(cones), n, slack_labels=tuple(labels))
