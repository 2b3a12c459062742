"""The problem as the mathematics reads: every quantity an affine function of ``y``.

    t(y) = t0 + E y,   t0 = −G_K^+ w + P s0

Each contact's normal force, tangential force and normal moment, the joint torques ``J^T t``, the
change ``y − y0`` and each box's quantity are kept as ``(a, c)`` with value ``a @ y + c``. The
cvxpy backend writes the problem from these terms (:mod:`.backends.cvxpy_`), and the tests hold
the kernel's rows against the same rows written from them (tests/reference_program.py). Nothing
else states them: every program graspopt solves is the rows :mod:`.assembly` writes from the
grasp's matrices.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..kinematics.grasp import Grasp
from ..linalg import Array, chop
from ..subspaces.decomposition import Decomposition
from .problem import Box, Contact, GraspProblem, problem_of, subspace_basis, theta_of


@dataclass(frozen=True)
class Affine:
    """``a @ y + c``: ``a`` (k, e) and ``c`` (k,), or (e,) and a scalar."""

    a: Array
    c: Array

    def __call__(self, y: Array) -> Array:
        return self.a @ y + self.c


@dataclass(frozen=True)
class ContactTerms(Contact):
    """One contact's normal force, tangential force and normal moment as functions of y.

    ``cone`` stacks the vector bounded by ``μ f_n − s``: ``(f·o1, f·o2)`` for a
    hard finger, ``(f·o1, f·o2, (μ/γ) m_n)`` for a soft finger; empty otherwise.
    """

    friction: float
    normal: Affine
    cone: Affine


@dataclass(frozen=True)
class BoxTerms(Box):
    """A box and its quantity ``f`` (k, width) and (k,) as a function of y."""

    f: Affine


@dataclass(frozen=True, kw_only=True)
class Statement(GraspProblem):
    """A problem with its affine terms: the forces ``t = t0 + E y`` [N, N·m] ((l, width) and (l,)),
    the torques ``τ = J^T t`` (q, width), the change ``y − y0``, and its contacts and boxes with
    theirs."""

    contacts: tuple[ContactTerms, ...]
    boxes: tuple[BoxTerms, ...]
    t: Affine
    torque: Affine
    change: Affine


def statement_of(
    g: Grasp, d: Decomposition, subspace: str = "active", parametric: bool = False, fiber: bool = True
) -> Statement:
    """The problem :func:`.problem.problem_of` states, with its terms, at the grasp's load and
    current forces (``g.load``, ``g.current_forces``; another call's: :meth:`Grasp.at`); in the
    parametric form with ``t0 = 0``, ``y0 = 0`` and the parameters as columns."""
    p = problem_of(g, d, subspace, parametric, fiber)
    # the variables: the coordinates of the basis (y, and the preload's for "designable"), then
    # the fiber's z where a displacement is bounded; z moves joints and the object, no force
    basis = subspace_basis(d, subspace)
    l, free = basis.shape
    e = p.e
    r = e - free
    basis = np.hstack([basis, np.zeros((l, r))])
    if parametric:  # columns (y, z, t0, y0, u_w): the parameters are t0, the current y, u_w
        t0, y0 = np.zeros(l), np.zeros(free)
        basis = np.hstack([basis, np.eye(l), np.zeros((l, free + 6))])
        change = Affine(np.hstack([np.eye(free, e), np.zeros((free, l)), -np.eye(free), np.zeros((free, 6))]),
                        np.zeros(free))  # fmt: skip
        along = Affine(np.hstack([np.zeros((r, free)), np.eye(r), np.zeros((r, l + free + 6))]), np.zeros(r))
        loaded = Affine(np.hstack([np.zeros((6, e + l + free)), np.eye(6)]), np.zeros(6))
    else:
        t0, y0, u_w = theta_of(d, subspace, g.load, g.current_forces)
        # y − y0 of the basis's coordinates, but of a designable one only the first d.e (a chosen
        # preload moves no joint)
        moving = d.e if subspace == "designable" else free
        change = Affine(np.eye(moving, e), -y0[:moving])
        along = Affine(np.eye(e)[free:], np.zeros(r))
        loaded = Affine(np.zeros((6, e)), u_w)
    JT = d.matrices.J.T
    # entries that are round-off of the factors' size are zeroed (exact zeros keep torques exact)
    torque_map = chop(JT @ basis, 1e-13 * float(np.linalg.norm(JT) * np.linalg.norm(basis)))
    torque = Affine(torque_map, JT @ t0)
    maps = _box_maps(d, {b.kind for b in p.boxes}, torque, change, along if r else None, loaded)
    boxes = tuple(BoxTerms(**_fields_of(box), f=maps[box.kind]) for box in p.boxes)
    words = {k: v for k, v in _fields_of(p).items() if k not in ("contacts", "boxes")}
    contacts = _contact_terms(g, d, basis, t0)
    return Statement(**words, contacts=contacts, boxes=boxes, t=Affine(basis, t0), torque=torque, change=change)


def _fields_of(x: Any) -> dict[str, Any]:
    """A dataclass's fields by name (what its subclass with terms is made from)."""
    return {f.name: getattr(x, f.name) for f in fields(x)}


def _contact_terms(g: Grasp, d: Decomposition, basis: Array, t0: Array) -> tuple[ContactTerms, ...]:
    m = d.matrices
    k = len(m.models)
    # every contact's (f·o1, f·o2, f·n) and (μ/γ) m·n at once, for the columns of the basis and t0:
    # (k, 3, width + 1) and (k, width + 1); a loop per contact costs ~20 numpy calls each
    cols = np.column_stack([basis, t0])
    w = (m.wrench_map @ cols).reshape(k, 6, cols.shape[1])
    frames = np.concatenate([m.tangents, m.normals[:, None, :]], axis=1)  # rows o1, o2, n
    local = frames @ w[:, :3]
    torsion = m.torsion[:, None] * (m.normals[:, None, :] @ w[:, 3:])[:, 0]
    out = []
    for i, (name, model) in enumerate(zip(g.contact_names, m.models, strict=True)):
        if model == "frictionless":  # t's one component is the normal force itself
            row = m.blocks[i].start
            normal = Affine(basis[row], t0[row])
            cone = Affine(np.zeros((0, basis.shape[1])), np.zeros(0))
        else:
            normal = Affine(local[i, 2, :-1], local[i, 2, -1])
            if model == "soft_finger":
                rows = np.vstack([local[i, :2], torsion[i]])
            else:  # a complete contact is bonded: no cone
                rows = local[i, :2] if model == "hard_finger" else local[i, :0]
            cone = Affine(rows[:, :-1], rows[:, -1])
        out.append(ContactTerms(name, model, float(m.friction[i]), normal, cone))
    return tuple(out)


def _box_maps(
    d: Decomposition, kinds: set[str], torque: Affine, change: Affine, along: Affine | None, loaded: Affine
) -> dict[str, Affine]:
    """The quantity of each of the ``kinds`` of box as a function of the variables (``along``: the
    fiber's coordinates ``z`` as one, when the program moves along it; else None; ``loaded``:
    ``u_w``, the object's displacement under the load change, (6, width) and (6,))."""
    out = {"joint_torque": torque}
    if kinds & {"joint_displacement", "joint_position"}:
        joints = Affine(d.active_to_joints @ change.a, d.active_to_joints @ change.c)  # Δq = M_q (y − y0) + N z
        if along is not None:
            joints = Affine(joints.a + d.fiber @ along.a, joints.c)
        out["joint_displacement"] = out["joint_position"] = joints
    if kinds & {"object_translation", "object_rotation"}:
        # Δu = (Δr, Δφ) = u_w + M_u (y − y0) [+ X z]
        moves = Affine(d.active_to_object @ change.a + loaded.a, d.active_to_object @ change.c + loaded.c)
        if along is not None:
            moves = Affine(moves.a + d.fiber_to_object @ along.a, moves.c)
        out["object_translation"] = Affine(moves.a[:3], moves.c[:3])
        out["object_rotation"] = Affine(moves.a[3:], moves.c[3:])
    return out
