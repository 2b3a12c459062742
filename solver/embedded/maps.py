"""A grasp's force program as fixed data and affine maps of the load, for a generated solver
(docs/export.md): everything but the load and the measured forces is constant for a fixed
geometry, so a solve is two small products, one cone program, and a read-out.

In the program's variables ``x`` (``y``, then the margin where it has one) the cone program
is Clarabel's ``min ½ xᵀPx + cᵀx  s.t.  G x + s = h, s ∈ K``, its rows reordered for QOCO: the
nonnegative rows first, then each second-order cone. With the load ``w`` (6) [N, N·m] and the
measured forces ``t_c`` (l) [N, N·m] (zeros: none), the program's parameters are
``θ = (t0, y0, u_w) = Θ_w w + Θ_t t_c`` (solver/optimisation/problem.py, parameters_of), so

    h = h0 − H_w w − H_t t_c,   c = c0 + C_w w + C_t t_c,
    t = T_w w + T_t t_c + E y,   Δq = D_y y + D_t t_c.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.grasp import grasp_of
from ..linalg import Array
from ..model.errors import SpecError
from ..model.schema import CONTACT_MODELS
from ..model.spec import GraspSpec
from ..results.compiled import CompiledGrasp, build


@dataclass(frozen=True)
class ExportMaps:
    """The program and its maps for one grasp (shapes: n variables, m cone rows, l, q)."""

    P: Array | None  # (n, n) [symmetric; None: a linear objective]
    G: Array  # (m, n)
    nonneg: int  # the first rows' count, then the second-order cones' sizes
    socs: tuple[int, ...]
    h0: Array  # (m,)
    H_w: Array  # (m, 6)
    H_t: Array  # (m, l)
    fixed_h0: Array  # (f,): the nonnegative rows no variable enters, h ≥ 0 there or infeasible
    fixed_H_w: Array  # (f, 6)
    fixed_H_t: Array  # (f, l)
    c0: Array  # (n,)
    C_w: Array  # (n, 6)
    C_t: Array  # (n, l)
    Y: Array  # (e, n): y = Y x
    T_w: Array  # (l, 6)
    T_t: Array  # (l, l)
    E: Array  # (l, e)
    D_y: Array  # (q, e)
    D_t: Array  # (q, l)
    models: tuple[str, ...]  # per contact, its model (solver/model/schema.py CONTACT_MODELS)
    normals: Array  # (k, 3)
    friction: Array  # (k,) μ (0: none)
    torsion: Array  # (k,) μ/γ [1/m] (0: none)
    contact_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    grasp_matrix: Array  # (6, l): G, to check that an answer balances its load
    range_G: Array  # (6, rank G): R(G) in scaled wrench coordinates (a load outside it is unbalanced)
    wrench_scale: Array  # (6,): 1 on forces, L on moments
    tolerance: float  # the spec's rank tolerance, as solve() decides an unbalanced load


def _refuse(field: str, why: str) -> SpecError:
    return SpecError([(field, f"cannot be exported: {why}")])


def exportable(spec: GraspSpec) -> CompiledGrasp:
    """The spec's compiled grasp, or the reason (a :class:`SpecError` naming the field) its
    program cannot be generated."""
    if spec.solver != "clarabel":
        raise _refuse("solver", f"{spec.solver!r} is not a cone program; the export generates one (clarabel)")
    compiled = build(grasp_of(spec))
    if compiled.fiber_width:
        raise _refuse("limits", "redundant joints under displacement bounds move along the fiber (not yet)")
    if compiled.clarabel.parametric.coordinates is not None:
        raise _refuse("limits", "a program stated in other coordinates (not yet)")
    return compiled


def export_maps(spec: GraspSpec) -> ExportMaps:
    """:class:`ExportMaps` of a validated spec (see :func:`exportable` for what it refuses)."""
    compiled = exportable(spec)
    d, pp = compiled.decomposition, compiled.clarabel.parametric
    prog, m = pp.program, d.matrices
    l = m.K.shape[0]  # noqa: E741
    e, q = d.E.shape[1], m.J.shape[1]
    Y_E, Y_P = d.coordinate_maps
    # θ = (t0, y0, u_w) in the load and the measured forces
    theta_w = np.vstack([-d.GK_pinv, np.zeros((e, 6)), d.load_to_object])
    theta_t = np.vstack([d.P @ Y_P, Y_E, d.load_to_object @ m.G])
    nonneg: list[list[int]] = []
    socs: list[list[int]] = []
    start = 0
    for kind, dim in prog.cones:
        (nonneg if kind == "nonneg" else socs).append(list(range(start, start + dim)))
        start += dim
    A = np.asarray(prog.A)
    # a nonnegative row no variable enters holds or not whatever the solver does: checked apart
    # (an interior-point method stalls on it)
    free = [r for block in nonneg for r in block if np.any(A[r])]
    fixed = [r for block in nonneg for r in block if not np.any(A[r])]
    if not free and not socs:  # a program of no constraint on its variables: kept as it is
        free, fixed = fixed, []
    order = free + [r for block in socs for r in block]
    moves_c = bool(pp.P_t.any())
    n = A.shape[1]
    moves, _ = d.displacement_map
    D = moves[:q]
    n_y = prog.n_y
    Y = np.zeros((n_y, n))
    Y[:, :n_y] = np.eye(n_y)
    contacts = spec.contacts
    return ExportMaps(
        P=None if prog.P is None else np.asarray(prog.P, dtype=float),
        G=A[order],
        nonneg=len(free),
        socs=tuple(len(b) for b in socs),
        h0=np.asarray(prog.b)[order],
        H_w=(pp.A_t @ theta_w)[order],
        H_t=(pp.A_t @ theta_t)[order],
        fixed_h0=np.asarray(prog.b)[fixed],
        fixed_H_w=(pp.A_t @ theta_w)[fixed].reshape(len(fixed), 6),
        fixed_H_t=(pp.A_t @ theta_t)[fixed].reshape(len(fixed), l),
        c0=np.asarray(prog.q, dtype=float),
        C_w=pp.P_t @ theta_w if moves_c else np.zeros((n, 6)),
        C_t=pp.P_t @ theta_t if moves_c else np.zeros((n, l)),
        Y=Y,
        T_w=-d.GK_pinv,
        T_t=d.P @ Y_P,
        E=d.E,
        D_y=D,
        D_t=-D @ Y_E,
        models=tuple(c.model for c in contacts),
        normals=np.asarray(m.normals, dtype=float),
        friction=np.asarray(m.friction, dtype=float),
        torsion=np.asarray(m.torsion, dtype=float),
        contact_names=tuple(c.name for c in contacts),
        joint_names=tuple(spec.joint_names),
        grasp_matrix=m.G,
        range_G=np.eye(6) if d.rank_G == 6 else d.range_G,  # every wrench resisted: nothing is off
        wrench_scale=np.array([1.0, 1.0, 1.0, m.length_scale, m.length_scale, m.length_scale]),
        tolerance=float(d.tolerance),
    )


def margins(maps: ExportMaps, t: Array) -> list[float | None]:
    """Each contact's friction margin [N] from ``t`` (docs/results.md, margins), as the C read-out
    computes it: ``μ f_n − ‖(f_t, (μ/γ) m_n)‖``, ``f_n`` for a frictionless contact, None bonded."""
    out: list[float | None] = []
    start = 0
    for model, n, mu, g in zip(maps.models, maps.normals, maps.friction, maps.torsion, strict=True):
        size = CONTACT_MODELS[model].size
        block = t[start : start + size]
        start += size
        if CONTACT_MODELS[model].bonded:
            out.append(None)
        elif size == 1:
            out.append(float(block[0]))
        else:
            f = block[:3]
            fn = float(f @ n)
            ft = f - fn * n
            mn = float(block[3]) if size == 4 else 0.0
            out.append(mu * fn - float(np.sqrt(ft @ ft + (g * mn) ** 2)))
    return out
