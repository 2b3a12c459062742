"""The value's adjoints at an optimum: its derivative with respect to ``G``, ``J``, the compliance,
the servos' compliances and each contact's rows (docs/results.md, gradients).

The program over ``y`` (``t = t0 + E y``) answers the same question as one over the physical
quantities, which has no basis in it::

    min f(t)   s.t.   t = t_c + K (J Δq − Gᵀ Δu),   G t + w = 0,   every limit on (t, Δq, Δu)

(``t_c + R(KJ) + R(KGᵀ)`` balanced by ``w`` is ``t0 + R(E)`` with the preload held: docs/method.md).
Its limits are the compiled program's rows, so Clarabel's multipliers ``z`` are theirs. Stationarity
in ``t`` and ``Δu`` then gives the equalities' multipliers in closed form: ``λ`` (l) and ``ν`` (6),
which is ``dV/dw``, the load gradient the parameters' envelope gives too. By the envelope theorem
``dV = ∂L/∂(G, J, K, rows)`` with ``(t, Δq, Δu, z, λ, ν)`` held: each adjoint is a few outer
products, and the decomposition, whose derivative would need the subspaces' own, never enters.
This holds where the ranks (``h``, ``e``, ``p``, the fiber's) stay as they are.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..kinematics.sensitivities import Adjoints
from ..linalg import Array
from ..optimisation.cone import ParametricProgram
from ..subspaces.decomposition import Decomposition
from .compiled import CompiledGrasp

#: Two candidates for the length scale within this (relative) of each other tie: a kink.
TIE = 1e-9
TIED = "the grasp's length scale, and two of its candidates tie"


@dataclass(frozen=True)
class _Direct:
    """The objective's own dependence on the matrices (adjoints of ``G``, ``J``, ``K``, ``C``)."""

    G: Array | float = 0.0
    J: Array | float = 0.0
    K: Array | float = 0.0
    compliance: Array | float = 0.0
    kink: str | None = None  # why the value has no derivative in the geometry, where it has none


@dataclass(frozen=True)
class Point:
    """What the adjoints are assembled from: the primal ``(t, Δq, Δu)``, the rows' multipliers ``z``,
    the equalities' ``λ`` and ``ν``, the objective's direct adjoints and the weight of ``Σ f_n``'s
    rows (normal_sum's objective) in the Lagrangian."""

    t: Array
    dq: Array
    du: Array
    z: Array
    lam: Array
    nu: Array
    direct: _Direct
    normal_sum: float


@dataclass(frozen=True)
class Lifted:
    """What the adjoints need of a program: the grasp's decomposition, the program's rows in their
    parametric form (over ``θ = (t0, y0, u_w)``: ``A_θ``'s t0 and u_w columns are the rows over
    ``t`` and ``Δu``), its subspace and fiber width, whether its value is ``−p`` (a maximum), and
    a memo for what is made once."""

    decomposition: Decomposition
    rows: ParametricProgram
    subspace: str
    fiber_width: int
    maximises: bool
    memo: dict[str, Any]


def lifted_of(compiled: CompiledGrasp) -> Lifted:
    """A solve's compiled program, as the adjoints read it."""
    p = compiled.clarabel.parametric
    made = compiled.memo.get("lifted")
    if made is None:
        made = Lifted(compiled.decomposition, p, compiled.subspace, compiled.fiber_width,
                      p.program.margin_index is not None, compiled.memo)  # fmt: skip
        compiled.memo["lifted"] = made
    return made


def optimum(lifted: Lifted, solution: Array, theta: Array, forces: Array | None, kind: str, z: Array) -> Point:
    """The point of a differentiable optimum ``solution`` = (y, z) of a program at ``θ`` with its
    multipliers ``z``, for the current ``forces`` (l,) [N, N·m] or None, of a ``kind`` of
    objective. Its ``direct.kink`` says where the geometry has no derivative."""
    d, p = lifted.decomposition, lifted.rows
    l = len(d.E)
    if lifted.subspace == "internal":  # every internal force moves, and no joint: t = t0 + A y
        q = d.matrices.J.shape[1]
        t, dq, du = theta[:l] + d.A @ solution[: d.h], np.zeros(q), np.zeros(6)
    else:
        t, dq, du = _state(d, solution, theta, d.e, lifted.fiber_width)
    f_t, direct = _objective(kind, d, t, np.zeros(l) if forces is None else forces, p.q_t[:l])
    lam, nu = equalities(lifted, f_t, z)
    return Point(t, dq, du, z, lam, nu, direct, 1.0 if kind == "normal_sum" else 0.0)


def with_length(lifted: Lifted, at: Point, pull: Callable[[Array], float] | None, z: Array) -> Point:
    """``at`` with ``pull(z) dL`` added to its direct adjoints: the program's data scale with the
    grasp's length scale ``L`` (moment axes of a capacity), which moves with ``G`` and the compliance."""
    if pull is None:
        return at
    gL = pull(z)
    if not gL:
        return at
    m, direct = lifted.decomposition.matrices, at.direct
    zeros = np.zeros_like(m.G), np.zeros_like(m.K)
    G = direct.G if isinstance(direct.G, np.ndarray) else zeros[0]
    C = direct.compliance if isinstance(direct.compliance, np.ndarray) else zeros[1]
    G, C, tie = _length_scale(m, gL, G, C)
    kink = direct.kink or (f"the direction scales its moments by {TIED}" if tie else None)
    return replace(at, direct=replace(direct, G=G, compliance=C, kink=kink))


def dual_response(lifted: Lifted, at: Point, zeta: Array) -> Point:
    """``at`` with its multipliers moved by ``ζ`` (rows) along the family that fits the same optimum:
    the part of the adjoints that depends on which multipliers are taken (linear in ``ζ``)."""
    lam, nu = equalities(lifted, np.zeros(len(at.t)), zeta)
    return replace(at, z=zeta, lam=lam, nu=nu, direct=_Direct(), normal_sum=0.0)


def primal_response(lifted: Lifted, at: Point, step: Array, kind: str) -> Point:
    """``at``'s adjoints' change as the primal moves by ``step`` = (y, z, …) along the optimal face
    (the multipliers stay: on the face a quadratic objective's gradient does not move)."""
    d = lifted.decomposition
    e, r = d.e, lifted.fiber_width
    if lifted.subspace == "internal":  # over every internal force: no joint moves
        dt, dq, du = d.A @ step[: d.h], np.zeros_like(at.dq), np.zeros(6)
    else:
        dy, along = step[:e], step[e : e + r]
        dt = d.E @ dy
        dq = d.active_to_joints @ dy + d.fiber[:, :r] @ along
        du = d.active_to_object @ dy + d.fiber_to_object[:, :r] @ along
    direct = _Direct()
    if kind == "min_effort":  # ‖Jᵀt‖²'s adjoint 2 t (Jᵀt)ᵀ, moved
        J = d.matrices.J
        direct = _Direct(J=2.0 * (np.outer(dt, J.T @ at.t) + np.outer(at.t, J.T @ dt)))
    return replace(at, t=dt, dq=dq, du=du, direct=direct)


def adjoints(lifted: Lifted, at: Point) -> Adjoints:
    """The value's adjoints at ``at`` (see the module)."""
    m = lifted.decomposition.matrices
    t, dq, du, z, lam = at.t, at.dq, at.du, at.z, at.lam
    K_lam = m.K @ lam
    gG = np.outer(at.nu, t) + np.outer(du, K_lam) + at.direct.G
    gJ = -np.outer(K_lam, dq) + np.outer(t, tables(lifted).torque @ z) + at.direct.J
    gK = -np.outer(lam, m.J @ dq - m.G.T @ du) + at.direct.K
    rows, friction, torsion = _contact_rows(lifted, z, t, at.normal_sum)
    sign = -1.0 if lifted.maximises else 1.0  # max_margin, a capacity: the value is −p
    compliance = servo = None
    if m.servo_compliance is not None:  # K = (C_s + J C_q Jᵀ)⁻¹: on to the compliances
        gC = -m.K @ gK @ m.K + at.direct.compliance
        gC = 0.5 * (gC + gC.T)
        gJ = gJ + 2.0 * gC @ m.J * m.servo_compliance
        compliance, servo = sign * gC, sign * np.einsum("ij,ik,kj->j", m.J, gC, m.J)
    bounds = sign * (tables(lifted).position @ z)
    return Adjoints(sign * gG, sign * gJ, compliance, servo, sign * rows, sign * friction, sign * torsion, t, bounds)


def equalities(lifted: Lifted, f_t: Array, z: Array) -> tuple[Array, Array]:
    """``(λ, ν)`` from stationarity: in ``t``, ``a + λ + Gᵀν = 0`` with ``a = ∇_t f − Σ z_r ∂g_r/∂t``
    (``C_r = −A_θ``'s t-columns); in ``Δq`` and ``Δu``, ``JᵀKλ = −b_q`` and ``GKλ = b_u``, the joints'
    and the object's limits' pull. ``ν`` follows from the last; ``Kλ`` is then moved the least onto
    the other two, which pin all of it but its preload part: the multipliers' round-off in ``a``,
    times a stiff ``K``, would otherwise be forces of their own."""
    m, tab = lifted.decomposition.matrices, tables(lifted)
    a = f_t + tab.A_t.T @ z
    b_u = -tab.A_u.T @ z
    nu = -(tab.M_pinv @ (b_u + tab.KGt.T @ a))
    pull = m.K @ (-a - m.G.T @ nu)
    off = tab.H @ pull - np.concatenate([-(tab.joint @ z), b_u])
    pull = pull - tab.H_pinv @ off
    return np.asarray(m.compliance @ pull, dtype=float), np.asarray(nu, dtype=float)


def _state(d: Decomposition, solution: Array | None, theta: Array, e: int, r: int) -> tuple[Array, Array, Array]:
    """``(t, Δq, Δu)`` of the optimum ``solution`` = (y, z): the forces, the set-points' change and the
    object's whole displacement from the reference state, with the fiber's ``z`` where the program
    moves along it."""
    l = len(d.E)
    assert solution is not None
    y, along = solution[:e], solution[e : e + r]
    t0, y0, u_w = theta[:l], theta[l : l + e], theta[-6:]
    dq = d.active_to_joints @ (y - y0) + d.fiber[:, :r] @ along
    du = u_w + d.active_to_object @ (y - y0) + d.fiber_to_object[:, :r] @ along
    return t0 + d.E @ y, dq, du


def _objective(kind: str, d: Decomposition, t: Array, t_c: Array, normal_rows: Array) -> tuple[Array, _Direct]:
    """``∇_t f`` of the physical objective and its direct adjoints. ``normal_rows``: Σ f_n's row
    over ``t`` (the program's own)."""
    m = d.matrices
    if kind == "normal_sum":
        return normal_rows, _Direct()
    if kind == "squared":
        return 2.0 * t, _Direct()
    if kind == "min_effort":  # ‖Jᵀt‖²
        tau = m.J.T @ t
        return 2.0 * m.J @ tau, _Direct(J=2.0 * np.outer(t, tau))
    if kind == "min_change":
        return _change(d, t, t_c)
    return np.zeros(len(t)), _Direct()  # max_margin: the objective is −s


def _change(d: Decomposition, t: Array, t_c: Array) -> tuple[Array, _Direct]:
    """``min_change``'s ``‖y − y0‖²`` as ``‖S⁻¹ Π (t − t_c)‖²``: ``E = S Ẽ`` with ``Ẽ`` orthonormal
    and ``Π = I − G_K⁺ G`` the active part of a balanced change; ``S`` scales moments by the length
    scale ``L`` (docs/method.md, the decomposition)."""
    m = d.matrices
    G, K, Gp = m.G, m.K, d.GK_pinv
    Pi = np.eye(len(t)) - Gp @ G
    u = t - t_c
    scale = 1.0 / m.unit_scale
    v = scale * (Pi @ u)
    w = scale * v
    Gamma = 2.0 * np.outer(w, u)  # ∂f/∂Π
    Mi = np.linalg.inv(G @ K @ G.T)
    Phi = Gamma @ G.T
    g_M = Gp.T @ Phi @ Mi
    gG = -(Mi @ Phi.T @ K) + g_M @ G @ K + g_M.T @ G @ K - Gp.T @ Gamma
    gK = -(Phi @ Mi @ G) + G.T @ g_M @ G
    gL = -2.0 * float(v[m.is_moment] @ v[m.is_moment]) / m.length_scale
    gC, tie = np.zeros_like(K), False
    if gL:
        gG, gC, tie = _length_scale(m, gL, gG, gC)
    kink = f"min_change's metric scales moments by {TIED}" if tie else None
    return 2.0 * Pi.T @ w, _Direct(G=gG, K=gK, compliance=gC, kink=kink)


def _length_scale(m, gL: float, gG: Array, gC: Array) -> tuple[Array, Array, bool]:  # type: ignore[no-untyped-def]
    """Add ``gL dL`` to the adjoints: ``L`` is the longest moment arm of a force column of ``G`` or
    ``sqrt(mean c_linear / mean c_angular)`` (solver/kernels/gjk.pyx), whichever is larger;
    and whether two of its candidates tie (a kink)."""
    forces = ~m.is_moment
    arms = np.linalg.norm(m.G[3:], axis=0) * forces
    c = np.diag(m.compliance)
    linear, angular = float(c[forces].mean()), float(c[m.is_moment].mean())
    ratio = float(np.sqrt(linear / angular)) if forces.any() and angular > 0 else 0.0
    candidates = np.append(arms, ratio)
    top = int(np.argmax(candidates))
    L = candidates[top]
    gG, gC = gG.copy(), gC.copy()
    if top < len(arms):
        gG[3:, top] += gL * m.G[3:, top] / L
    else:  # d ratio = ratio/2 (d mean_lin / mean_lin − d mean_ang / mean_ang)
        idx = np.arange(len(c))
        gC[idx[forces], idx[forces]] += gL * 0.5 * L / (linear * forces.sum())
        gC[idx[m.is_moment], idx[m.is_moment]] -= gL * 0.5 * L / (angular * m.is_moment.sum())
    return gG, gC, int((candidates >= L * (1.0 - TIE)).sum()) > 1


def _contact_rows(lifted: Lifted, z: Array, t: Array, normal_sum: float) -> tuple[Array, Array, Array]:
    """Per contact, the weights of ``dR·t_i`` (k, 4) and the partials in μ and in μ/γ (k,).

    A contact's margin rows (the cone's, or a pyramid's facets) are combinations of its scalars
    ``(μ f_n, f·o1, f·o2, (μ/γ) m_n)``: their multipliers' pull ``Σ z_r C_r`` on its forces is
    ``Ωᵀ B`` with ``B`` those scalars' rows, which gives ``Ω`` (a cone: its multipliers)."""
    tab = tables(lifted)
    omega = (tab.omega @ (-(tab.A_t.T @ (tab.is_margin * z)))).reshape(-1, 4)  # C_r = −A_θ's t-columns
    rows = -omega * tab.scale
    rows[:, 0] += normal_sum - tab.normal @ z
    Rt = (tab.R * t) @ tab.blocks.T  # (4, k): each contact's scalars
    return rows, -omega[:, 0] * Rt[0] * tab.frictional, -omega[:, 3] * Rt[3] * tab.frictional


@dataclass(frozen=True)
class Tables:
    """What the adjoints read of a compiled grasp, made once: the program's ``A_θ`` columns of
    ``t0`` and ``u_w``; per row which limit it is (``is_margin``; ``normal`` (k, rows) +1 on a
    contact's f_min row, −1 on its f_max; ``torque`` and ``joint`` (q, rows) the signs with which
    ``Jᵀt`` and ``Δq`` enter; ``position`` (q, rows) ``−∂g/∂q`` of the URDF position limits'
    rows); the contacts' rows ``R`` (4, l), block indicator (k, l), each row's scale
    ``(μ, 1, 1, μ/γ)`` (k, 4), whether it is frictional, and ``omega`` (4k, l) taking a pull on
    ``t`` to each contact's ``Ω``; ``K Gᵀ``, ``(G K Gᵀ)⁺``, ``H = [Jᵀ; G]`` and ``H⁺``."""

    A_t: Array
    A_u: Array
    is_margin: Array
    normal: Array
    torque: Array
    joint: Array
    position: Array
    R: Array
    blocks: Array
    scale: Array
    frictional: Array
    omega: Array
    KGt: Array
    M_pinv: Array
    H: Array
    H_pinv: Array


def tables(lifted: Lifted) -> Tables:
    """The program's :class:`Tables`, made on first use."""
    made = lifted.memo.get("adjoint tables")
    if made is None:
        made = lifted.memo.setdefault("adjoint tables", _tables(lifted))
    return made


def _pinv(M: Array) -> Array:
    return np.asarray(np.linalg.pinv(M), dtype=float)


def _tables(lifted: Lifted) -> Tables:
    p, m = lifted.rows, lifted.decomposition.matrices
    l, (k, q) = m.J.shape[0], (len(m.models), m.J.shape[1])
    labels = p.program.row_labels
    n = len(labels)
    is_margin, normal, torque, joint = np.zeros(n), np.zeros((k, n)), np.zeros((q, n)), np.zeros((q, n))
    position = np.zeros((q, n))  # −∂g_r/∂q_j of the URDF position limits' rows: q_max − q − Δq, Δq − q_min + q
    signs = {"normal_force_min": 1.0, "normal_force_max": -1.0, "joint_torque_max": 1.0, "joint_torque_min": -1.0,
             "joint_displacement_max": -1.0, "joint_position_max": -1.0, "joint_displacement_min": 1.0,
             "joint_position_min": 1.0}  # fmt: skip
    for r, (kind, i, j) in enumerate(labels):
        if kind == "margin":
            is_margin[r] = 1.0
        elif kind.startswith("normal_force"):
            normal[i, r] = signs[kind]
        elif kind.startswith("joint_torque"):
            torque[j, r] = signs[kind]
        elif kind in signs:
            joint[j, r] = signs[kind]
        if kind.startswith("joint_position"):
            position[j, r] = -signs[kind]
    R, blocks, scale = np.zeros((4, l)), np.zeros((k, l)), np.zeros((k, 4))
    omega, frictional = np.zeros((4 * k, l)), np.zeros(k)
    for i, model in enumerate(m.models):
        b = m.blocks[i]
        S = m.wrench_map[6 * i : 6 * i + 6, b]
        n_i, (o1, o2) = m.normals[i], m.tangents[i]
        R[:, b] = np.vstack([n_i @ S[:3], o1 @ S[:3], o2 @ S[:3], n_i @ S[3:]])
        blocks[i, b] = 1.0
        frictional[i] = float(model in ("hard_finger", "soft_finger"))
        scale[i] = [m.friction[i] if frictional[i] else 1.0, 1.0, 1.0, m.torsion[i]]
        if m.bonded[i]:
            continue
        used = [0, 1, 2, 3] if model == "soft_finger" else ([0, 1, 2] if frictional[i] else [0])
        B = scale[i, used, None] * R[used][:, b]
        omega[4 * i + np.array(used), b] = np.linalg.pinv(B.T)
    KGt = m.K @ m.G.T
    H = np.vstack([m.J.T, m.G])
    return Tables(
        np.ascontiguousarray(p.A_t[:, :l]), np.ascontiguousarray(p.A_t[:, -6:]), is_margin, normal, torque, joint,
        position, R, blocks, scale, frictional, omega, KGt, _pinv(m.G @ KGt), H, _pinv(H),
    )  # fmt: skip
