"""The straightforward pipeline of a new geometry, in numpy and scipy, written from the method's
definitions: the floor graspopt's ``cold`` path is read against (the bench's ``pipeline``).

What a user with the paper at hand writes for a grasp in the geometry form (joints and links):
``G``, ``J`` and ``K`` from the contacts and joints, the decomposition by SVDs
(Propositions 1 and 2), the preload of the current forces, and the max-margin cone program over
``y`` and the margin ``s``, set up and solved by Clarabel. None of graspopt is imported: only its
answer is compared (the bench's ``agree``).

Covered: every contact model, exact cones, the normal-force bounds and joint torque bounds, the
``max_margin`` objective. Anything else (a URDF robot, the matrix form, displacement bounds, pyramids, another
objective) is None: not a floor the user would write this way.
"""

from __future__ import annotations

from typing import Any

import clarabel
import numpy as np
import scipy.linalg
from scipy import sparse

Array = np.ndarray

#: Per model: the components of its block of ``t`` (``f``: the force, ``fn``: along the normal,
#: ``m``: the moment, ``mn``: about the normal).
BLOCKS = {"frictionless": ("fn",), "hard_finger": ("f",), "soft_finger": ("f", "mn"), "complete": ("f", "m")}


def covered(spec: dict[str, Any]) -> bool:
    """Whether the pipeline states this spec's program (see the module docstring)."""
    limits = spec.get("limits") or {}
    objective = (spec.get("objective") or {}).get("kind", "max_margin")
    uncovered = ("joint_displacement", "object_displacement")
    return (
        "joints" in spec
        and objective == "max_margin"
        and (spec.get("friction_model") or {}).get("kind", "cone") == "cone"
        and not any(limits.get(k) is not None for k in uncovered)
        and not isinstance(limits.get("joint_torque"), dict)  # bounds keyed by joint name
        and all("linear" in (c.get("compliance") or {}) for c in spec["contacts"])
    )


def selection(model: str, n: Array) -> Array:
    """``S_i`` (6 × b): the contact's world wrench ``(f, m)`` from its components."""
    cols = []
    for part in BLOCKS[model]:
        if part in ("fn", "mn"):
            col = np.zeros((6, 1))
            col[(0 if part == "fn" else 3) : (3 if part == "fn" else 6), 0] = n
            cols.append(col)
        else:
            rows = slice(0, 3) if part == "f" else slice(3, 6)
            block = np.zeros((6, 3))
            block[rows] = np.eye(3)
            cols.append(block)
    return np.hstack(cols)


def skew(v: Array) -> Array:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def matrices(spec: dict[str, Any]) -> tuple[Array, Array, Array, list[Array], list[str]]:
    """``G`` (6 × l), ``J`` (l × q), ``K`` (l × l), the selections and the models."""
    p = np.asarray(spec.get("reference_point", [0.0, 0.0, 0.0]), dtype=float)
    contacts = spec["contacts"]
    normals = [np.asarray(c["normal"], dtype=float) / np.linalg.norm(c["normal"]) for c in contacts]
    models = [c["model"] for c in contacts]
    S = [selection(m, n) for m, n in zip(models, normals, strict=True)]
    G = np.hstack([np.block([[np.eye(3), np.zeros((3, 3))], [skew(np.asarray(c["position"]) - p), np.eye(3)]]) @ s
                   for c, s in zip(contacts, S, strict=True)])  # fmt: skip
    joints = spec["joints"]
    index = {j["name"]: i for i, j in enumerate(joints)}
    J = np.zeros((G.shape[1], len(joints)))
    compliance, row = [], 0
    for c, s in zip(contacts, S, strict=True):
        at = np.asarray(c["position"], dtype=float)
        D = np.zeros((6, len(joints)))
        name = c.get("link")
        while name is not None:  # the joints from the contact's link to the base
            j = joints[index[name]]
            axis = np.asarray(j["axis"], dtype=float) / np.linalg.norm(j["axis"])
            if j.get("type", "revolute") == "revolute":
                D[:, index[name]] = np.concatenate([np.cross(axis, at - np.asarray(j["origin"], dtype=float)), axis])
            else:
                D[:3, index[name]] = axis
            name = j.get("parent")
        J[row : row + s.shape[1]] = s.T @ D
        comp = c["compliance"]
        compliance += [comp["angular"] if part.startswith("m") else comp["linear"]
                       for part in BLOCKS[c["model"]] for _ in range(1 if len(part) == 2 else 3)]  # fmt: skip
        row += s.shape[1]
    servo = np.diag([1.0 / j["stiffness"] for j in joints])
    K = np.linalg.inv(np.diag(compliance) + J @ servo @ J.T)
    return G, J, K, S, models


def orth_of_null(Q: Array) -> Array:
    """``N(Q)`` with ``Q``'s columns equilibrated first (``N(QD) = D⁻¹ N(Q)``)."""
    d = np.linalg.norm(Q, axis=0)
    d[d == 0.0] = 1.0
    return scipy.linalg.null_space(Q / d) / d[:, None]


def decomposition(G: Array, J: Array, K: Array) -> tuple[Array, Array, Array]:
    """``(G_K^+, E, P)`` by Propositions 1 and 2: ``P`` first, ``E`` the ``h − p`` leading
    directions of ``R(A B1)``."""
    GK = K @ G.T @ np.linalg.inv(G @ K @ G.T)
    A = scipy.linalg.null_space(G)
    h = A.shape[1]
    C = scipy.linalg.null_space(J.T)
    B0 = orth_of_null(np.hstack([A, -C]))
    P = scipy.linalg.orth(A @ B0[:h]) if B0.size else np.zeros((G.shape[1], 0))
    B = orth_of_null(np.hstack([A, -K @ J, K @ G.T]))
    U, _, _ = np.linalg.svd(A @ B[:h], full_matrices=False)
    return GK, U[:, : h - P.shape[1]], P


def margin(spec: dict[str, Any]) -> float | None:
    """The best worst margin [N] of a new geometry, computed from scratch; None where not covered."""
    if not covered(spec):
        return None
    P, q, A, b, cones = program(spec)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    found = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    # AlmostSolved: within reduced tolerances (seen on random-64), what a user would take too
    return float(found.x[-1]) if str(found.status) in ("Solved", "AlmostSolved") else None


def program(spec: dict[str, Any]) -> tuple[Any, Array, Any, Array, list[Any]]:
    """The max-margin program of a covered spec in Clarabel's form ``(P, q, A, b, cones)``, stated by
    hand from the definitions: the bench's ``floor`` is Clarabel alone on it."""
    G, J, K, S, models = matrices(spec)
    GK, E, P = decomposition(G, J, K)
    load = spec.get("load") or {}
    w = np.concatenate([load.get("force", [0.0] * 3), load.get("moment", [0.0] * 3)])
    t0 = -GK @ w
    if spec.get("current_forces") is not None:  # its preload part: t = K G^T a + E b + P s
        split = np.linalg.lstsq(np.hstack([K @ G.T, E, P]), np.asarray(spec["current_forces"], float), rcond=None)[0]
        t0 = t0 + P @ split[6 + E.shape[1] :]
    return _stated(spec, S, models, J, E, t0)


def _stated(
    spec: dict[str, Any], S: list[Array], models: list[str], J: Array, E: Array, t0: Array
) -> tuple[Any, Array, Any, Array, list[Any]]:
    """max s over ``x = (y, s)`` with ``t = t0 + E y``, in Clarabel's form ``b − A x ∈ K``."""
    e = E.shape[1]
    limits = spec.get("limits") or {}
    f_min, f_max = limits.get("normal_force") or (0.0, None)
    rows: list[tuple[Array, Array]] = []  # (a, c): a·(y, s) + c ∈ the row's cone
    cones: list[Any] = []
    nonneg: list[tuple[Array, float]] = []
    at = 0
    for c, s, model in zip(spec["contacts"], S, models, strict=True):
        b = s.shape[1]
        W = s  # the world wrench of this contact from its block
        block = slice(at, at + b)
        at += b
        if model == "complete":
            continue
        n = np.asarray(c["normal"], dtype=float) / np.linalg.norm(c["normal"])
        force = W[:3]  # (3, b)
        fn = n @ force  # over the block
        fn_y, fn_0 = fn @ E[block], fn @ t0[block]
        mu = c.get("friction") or 1.0
        nonneg.append((np.append(fn_y, 0.0), fn_0 - f_min))
        if f_max is not None:
            nonneg.append((np.append(-fn_y, 0.0), f_max - fn_0))
        if model == "frictionless":
            nonneg.append((np.append(fn_y, -1.0), fn_0))
            continue
        o1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        o1 /= np.linalg.norm(o1)
        o2 = np.cross(n, o1)
        terms = [(mu * fn, -1.0), (o1 @ force, 0.0), (o2 @ force, 0.0)]
        if model == "soft_finger":
            terms.append((mu / c["torsional_friction"] * (n @ W[3:]), 0.0))
        a = np.array([np.append(v @ E[block], ds) for v, ds in terms])
        rows.append((a, np.array([v @ t0[block] for v, _ in terms])))
        cones.append(clarabel.SecondOrderConeT(len(terms)))
    torque = limits.get("joint_torque")
    if torque is not None:
        bound = np.broadcast_to(np.asarray(torque, dtype=float), (J.shape[1],))
        tau_y, tau_0 = J.T @ E, J.T @ t0
        for j in range(J.shape[1]):
            nonneg.append((np.append(-tau_y[j], 0.0), bound[j] - tau_0[j]))
            nonneg.append((np.append(tau_y[j], 0.0), bound[j] + tau_0[j]))
    a_all = [np.array([a for a, _ in nonneg])] + [a for a, _ in rows]
    c_all = [np.array([c for _, c in nonneg])] + [c for _, c in rows]
    A = sparse.csc_matrix(-np.vstack(a_all))
    q = np.zeros(e + 1)
    q[e] = -1.0
    cones_all = [clarabel.NonnegativeConeT(len(nonneg)), *cones]
    return sparse.csc_matrix((e + 1, e + 1)), q, A, np.concatenate(c_all), cones_all
