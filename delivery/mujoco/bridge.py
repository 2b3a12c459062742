"""A MuJoCo state as a grasp spec: contacts, ``G``, ``J`` and the springs read from the simulation
(docs/mujoco.md).

MuJoCo's contact frame: ``frame[0:3]`` is the normal, pointing from geom1 to geom2, and
``mj_contactForce`` gives the force geom1 exerts on geom2 in that frame (normal, two tangents,
torsion, two rolling). The spec's normal points into the object and its forces act on the object,
so a contact whose object side is geom1 is turned round (:attr:`Touch.sign`).
"""

from __future__ import annotations

import functools
import math
import weakref
from collections.abc import Sequence, Set
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from graspopt.solver.kernels import gjk as kernel
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.kinematics.matrices import transmits
from graspopt.solver.kinematics.resolve import parse_spec
from graspopt.solver.linalg import Array
from graspopt.solver.model.errors import SceneError, SpecError
from graspopt.solver.model.schema import BLOCK_SIZE, Load, load_shape
from graspopt.solver.model.spec import GraspSpec, spec_errors
from graspopt.solver.results.validity import thresholds
from pydantic import ValidationError
from pydantic_core import PydanticCustomError

#: The spec's contact model of MuJoCo's ``condim``.
CONDIM_MODELS = {1: "frictionless", 3: "hard_finger", 4: "soft_finger", 6: "complete"}
#: Shear and torsion have no spring in MuJoCo (friction is a velocity constraint, rigid with
#: noslip iterations): the spec states them as this fraction of the normal compliance.
TANGENTIAL_RATIO = 1e-4
_OBJ = mujoco.mjtObj


def name_of(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> str:
    """MuJoCo's name of an element, or ``geom7`` for an unnamed one."""
    return mujoco.mj_id2name(model, kind, index) or f"{kind.name.removeprefix('mjOBJ_').lower()}{index}"


def body_id(model: mujoco.MjModel, name: str, what: str) -> int:
    index = mujoco.mj_name2id(model, _OBJ.mjOBJ_BODY, name)
    if index < 0:
        names = [name_of(model, _OBJ.mjOBJ_BODY, b) for b in range(1, model.nbody)]
        shown = ", ".join(names[:12]) + (f", … ({len(names)} in all)" if len(names) > 12 else "")
        raise SceneError(what, f"no body {name!r} in the scene; bodies: {shown}")
    return int(index)


def subtree(model: mujoco.MjModel, root: int) -> set[int]:
    """The bodies of ``root``'s subtree (itself included)."""
    out = {root}
    for b in range(root + 1, model.nbody):  # a parent's index is below its children's
        if int(model.body_parentid[b]) in out:
            out.add(b)
    return out


@dataclass(frozen=True, slots=True)
class Touch:
    """One active contact of the object: MuJoCo's index, the other body, and the orientation."""

    index: int
    name: str
    body: int  # the body the object touches (a hand body, or a fixed one)
    sign: float  # +1: the object is geom2 (MuJoCo's frame as the spec's), -1: it is geom1
    model: str


@dataclass(frozen=True)
class HandJoint:
    """A hinge or slide joint of the hand, with its servos' stiffness."""

    name: str
    dof: int
    qpos: int
    prismatic: bool
    stiffness: float  # [N·m/rad or N/m]: position servos (kp gear²) plus the joint's own spring
    actuators: tuple[int, ...]  # its position servos
    gears: tuple[float, ...]
    torque_bound: float | None  # [N·m or N]: the servos' force ranges through their gears; None: unlimited


def hand_joints(model: mujoco.MjModel, hand: Set[int]) -> list[HandJoint]:
    """The hand's joints in MuJoCo's order, refusing what the method cannot take."""
    out = []
    for j in range(model.njnt):
        if int(model.jnt_bodyid[j]) not in hand:
            continue
        name, kind = name_of(model, _OBJ.mjOBJ_JOINT, j), mujoco.mjtJoint(model.jnt_type[j])
        if kind not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            raise SceneError(
                f"joint {name!r}",
                f"a {kind.name.removeprefix('mjJNT_').lower()} joint: the bridge takes hinge and slide joints "
                "(give hand= a body below it, or model it as hinges)",
            )
        actuators, gears, stiffness, bound = [], [], float(model.jnt_stiffness[j]), 0.0
        for a in range(model.nu):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or int(model.actuator_trnid[a, 0]) != j:
                continue
            kp = _position_gain(model, a)
            if kp is not None:
                gear = float(model.actuator_gear[a, 0])
                actuators.append(a)
                gears.append(gear)
                stiffness += kp * gear * gear
                lo, hi = model.actuator_forcerange[a]
                limited = model.actuator_forcelimited[a] == 1 or (  # 2: auto, limited where a range is given
                    model.actuator_forcelimited[a] == 2 and lo < hi
                )
                bound += min(-lo, hi) * abs(gear) if limited else np.inf
        if not actuators:
            raise SceneError(
                f"joint {name!r}",
                "has no position servo (a <position> actuator): the method needs each hand joint's stiffness "
                "and set-point; give hand= a body that leaves it out, or add the servo",
            )
        out.append(
            HandJoint(
                name,
                int(model.jnt_dofadr[j]),
                int(model.jnt_qposadr[j]),
                kind == mujoco.mjtJoint.mjJNT_SLIDE,
                stiffness,
                tuple(actuators),
                tuple(gears),
                float(bound) if np.isfinite(bound) else None,
            )
        )
    return out


def _position_gain(model: mujoco.MjModel, a: int) -> float | None:
    """``kp`` of a position servo (force = kp (ctrl − length) − kv velocity), else None."""
    fixed = model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
    affine = model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
    kp = float(model.actuator_gainprm[a, 0])
    if fixed and affine and kp > 0 and np.isclose(float(model.actuator_biasprm[a, 1]), -kp):
        return kp
    return None


def touches(
    model: mujoco.MjModel, data: mujoco.MjData, obj: Set[int], hand: Set[int], allow_none: bool = False
) -> list[Touch]:
    """The object's active contacts, in MuJoCo's order; several on one geom pair are numbered."""
    con = data.contact
    bodies = model.geom_bodyid[con.geom]  # (ncon, 2): each side's body
    inside = _members(model, obj)[bodies]  # (ncon, 2): each side in the object
    active = (con.efc_address >= 0) & (con.exclude == 0) & (inside[:, 0] != inside[:, 1])
    out: list[Touch] = []
    seen: dict[str, int] = {}
    # as Python lists: a numpy scalar per use, or an array per field selected, costs more
    names = geom_names(model)
    geoms, sides, dims, second = con.geom.tolist(), bodies.tolist(), con.dim.tolist(), inside[:, 1].tolist()
    for i in np.flatnonzero(active).tolist():
        (g1, g2), (b1, b2), dim = geoms[i], sides[i], dims[i]
        mine, other, body = (g2, g1, b1) if second[i] else (g1, g2, b2)
        if body not in hand and int(model.body_weldid[body]) != 0:
            raise SceneError(
                f"contact {name_of(model, _OBJ.mjOBJ_GEOM, other)!r}",
                f"the object touches body {name_of(model, _OBJ.mjOBJ_BODY, body)!r}, which is neither the hand "
                "nor fixed to the world: include it in hand=",
            )
        if dim not in CONDIM_MODELS:
            raise SceneError(f"contact {i}", f"condim {dim} is not 1, 3, 4 or 6")
        pair = f"{names[other]}/{names[mine]}"
        seen[pair] = seen.get(pair, 0) + 1
        name = pair if seen[pair] == 1 else f"{pair}#{seen[pair]}"
        out.append(Touch(i, name, body, 1.0 if second[i] else -1.0, CONDIM_MODELS[dim]))
    if not out and not allow_none:
        raise SceneError("object", "touches nothing in this state (step the simulation until it is grasped)")
    return out


#: Each model's geom names, read once (a control loop names its contacts at every step).
_GEOM_NAMES: weakref.WeakKeyDictionary[mujoco.MjModel, tuple[str, ...]] = weakref.WeakKeyDictionary()


def geom_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """:func:`name_of` each geom of ``model``, in index order."""
    if model not in _GEOM_NAMES:
        _GEOM_NAMES[model] = tuple(name_of(model, _OBJ.mjOBJ_GEOM, g) for g in range(model.ngeom))
    return _GEOM_NAMES[model]


def _members(model: mujoco.MjModel, bodies: Set[int]) -> np.ndarray:
    """Per body of the model, whether it is one of ``bodies`` (a mask to index by body)."""
    mask = np.zeros(model.nbody, dtype=bool)
    mask[list(bodies)] = True
    return mask


def _frames(data: mujoco.MjData, contacts: Sequence[Touch]) -> tuple[Array, Array, Array]:
    """Positions (k, 3) [m], inward normals (k, 3) and MuJoCo's frames (k, 3, 3) turned to match."""
    at = [t.index for t in contacts]
    signs = np.array([t.sign for t in contacts]).reshape(-1, 1, 1)
    frames = signs * data.contact.frame[at].reshape(-1, 3, 3)
    return data.contact.pos[at].reshape(-1, 3), frames[:, 0, :].copy(), frames


def hand_jacobian(
    model: mujoco.MjModel, data: mujoco.MjData, contacts: list[Touch], joints: list[HandJoint], normals: Array
) -> Array:
    """``J`` (l × q): ``mj_jac`` at each contact point on the touching body, over the hand's joints,
    reduced to the components of the contact's block (a base contact has zero rows)."""
    dofs = [j.dof for j in joints]
    rows = []
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for t, n in zip(contacts, normals, strict=True):
        mujoco.mj_jac(model, data, jacp, jacr, data.contact[t.index].pos, t.body)
        lin, ang = jacp[:, dofs], jacr[:, dofs]
        rows.append(
            {"frictionless": [n @ lin], "hard_finger": [lin], "soft_finger": [lin, n @ ang], "complete": [lin, ang]}[
                t.model
            ]
        )
    return np.vstack([np.atleast_2d(r) for block in rows for r in block]).reshape(-1, len(joints))


def normal_stiffness(model: mujoco.MjModel, data: mujoco.MjData, contact: Touch) -> float:
    """The contact's normal stiffness at this state [N/m], from its constraint's impedance.

    At rest MuJoCo's normal force is ``f = −k_p imp r / R`` (``r`` the penetration beyond the
    margin, ``imp`` the impedance and ``R = (1 − imp)/imp · A_ii`` the regulariser), both
    depending on ``r``; its derivative is the stiffness: ``(k_p/R)(imp + r imp' (2 − imp)/(1 − imp))``.
    """
    row = int(data.contact[contact.index].efc_address)
    k, _, imp, dimp = (float(v) for v in data.efc_KBIP[row])
    r = float(data.efc_pos[row] - data.efc_margin[row])
    stiffness = k / float(data.efc_R[row]) * (imp + r * dimp * (2.0 - imp) / (1.0 - imp))
    if not stiffness > 0.0:
        raise SceneError(f"contact {contact.name!r}", "has no normal stiffness in this state (not penetrating)")
    return stiffness


def contact_forces(
    model: mujoco.MjModel, data: mujoco.MjData, contacts: Sequence[Touch], frames: Array | None = None
) -> Array:
    """``t`` (l) of the state: ``mj_contactForce`` per contact, on the object, in the spec's
    components (``frames``: the contacts' as :func:`_frames` turns them, when read already)."""
    frames = _frames(data, contacts)[2] if frames is None else frames
    local = np.zeros((len(contacts), 6))  # per contact, in its frame: normal, two tangents, torsion, rolling
    for row, t in zip(local, contacts, strict=True):
        mujoco.mj_contactForce(model, data, t.index, row)
    # per contact: (f_n, force (3), torsion, moment (3)); the frames are already turned to the object's side
    read = np.empty((len(contacts), 8))
    read[:, 0], read[:, 4] = local[:, 0], local[:, 3]  # the torsion turns with the frame: on the object about n
    read[:, 1:4] = np.einsum("kji,kj->ki", frames, local[:, :3])
    read[:, 5:8] = np.einsum("kji,kj->ki", frames, local[:, 3:6])
    return read.reshape(-1)[_components(tuple(t.model for t in contacts))]


#: Which of a contact's (f_n, force (3), torsion, moment (3)) its model's block of ``t`` holds.
_BLOCKS = {"frictionless": (0,), "hard_finger": (1, 2, 3), "soft_finger": (1, 2, 3, 4), "complete": (1, 2, 3, 5, 6, 7)}


@functools.lru_cache(maxsize=64)
def _components(models: tuple[str, ...]) -> np.ndarray:
    """Where ``t``'s entries sit in the contacts' rows of 8 (:func:`contact_forces`), flattened."""
    return np.array([8 * k + c for k, m in enumerate(models) for c in _BLOCKS[m]], dtype=np.intp)


@dataclass(frozen=True)
class Measured:
    """What a control loop reads of a state at each step, without making a spec: the object's
    contacts, their positions (k, 3) [m] and inward normals (k, 3), and the measured forces
    ``t`` (l) [N, N·m] in the spec's components."""

    contacts: tuple[Touch, ...]
    positions: Array
    normals: Array
    forces: Array

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.contacts)

    @property
    def squeeze(self) -> float:
        """Σ f_n [N]: each contact's block of ``t`` along its normal."""
        out, at = 0.0, 0
        for t, n in zip(self.contacts, self.normals, strict=True):
            size = BLOCK_SIZE[t.model]
            out += normal_force(self.forces[at : at + size], n)
            at += size
        return out


def normal_force(block: Array, normal: Array) -> float:
    """A contact's normal force [N] from its block of ``t`` (a frictionless one's is the normal force)."""
    return float(block[0]) if block.size == 1 else float(block[:3] @ normal)


def measure(model: mujoco.MjModel, data: mujoco.MjData, obj: Set[int], hand: Set[int]) -> Measured | None:
    """The object's contacts and their measured forces in ``data``'s state (after ``mj_forward``);
    None when it touches nothing."""
    contacts = touches(model, data, obj, hand, allow_none=True)
    return measured(model, data, contacts) if contacts else None


def measured(model: mujoco.MjModel, data: mujoco.MjData, contacts: Sequence[Touch]) -> Measured:
    """The positions, normals and forces of ``contacts`` in ``data``'s state."""
    positions, normals, frames = _frames(data, contacts)
    return Measured(tuple(contacts), positions, normals, contact_forces(model, data, contacts, frames))


def object_load(model: mujoco.MjModel, data: mujoco.MjData, obj: Set[int], root: int) -> Array:
    """The object's weight plus its bodies' ``xfrc_applied``, about its centre of mass (6) [N, N·m]."""
    com = data.subtree_com[root]
    w = np.zeros(6)
    w[:3] = model.body_subtreemass[root] * model.opt.gravity
    for b in obj:
        f, m = data.xfrc_applied[b, :3], data.xfrc_applied[b, 3:]
        w[:3] += f
        w[3:] += m + np.cross(data.xipos[b] - com, f)
    return w


def grasp_matrix(positions: Array, normals: Array, models: list[str], reference: Array) -> Array:
    return kernel.grasp_matrix(positions, reference, kernel.wrench_map(transmits(tuple(models)), normals))


def _contact_entry(model: mujoco.MjModel, data: mujoco.MjData, t: Touch, position: Array, normal: Array) -> dict:
    c = data.contact[t.index]
    entry: dict[str, Any] = {"name": t.name, "position": position.tolist(), "normal": normal.tolist(), "model": t.model}
    if t.model != "frictionless":
        if not math.isclose(c.friction[0], c.friction[1], rel_tol=1e-5, abs_tol=1e-8):
            raise SceneError(f"contact {t.name!r}", "anisotropic friction: the spec's cones are isotropic")
        entry["friction"] = float(c.friction[0])
    if t.model == "soft_finger":
        entry["torsional_friction"] = float(c.friction[2])
    normal_c = 1.0 / normal_stiffness(model, data, t)
    tangential = TANGENTIAL_RATIO * normal_c
    compliance: dict[str, float] = {"normal": normal_c, "tangential": tangential}
    if t.model == "soft_finger":
        compliance["torsional"] = tangential / float(c.friction[2]) ** 2
    elif t.model == "complete":
        compliance["angular"] = tangential / max(float(c.friction[2]), 1e-3) ** 2
    entry["compliance"] = compliance
    return entry


@dataclass(frozen=True)
class Parts:
    """What the bridge reads of a scene for one object whatever its state: the object's body and
    its subtree, the hand's bodies and its joints."""

    root: int  # the object's body
    bodies: frozenset[int]  # the object's subtree
    hand: frozenset[int]
    joints: tuple[HandJoint, ...]


@dataclass(frozen=True)
class Grasp(Parts):
    """The parts, and the object's contacts in one state."""

    contacts: tuple[Touch, ...]


def parts_of(model: mujoco.MjModel, object: str, hand: str | None = None) -> Parts:  # noqa: A002
    """The :class:`Parts` of ``object`` (see :func:`spec_from_mujoco`), refusing what the bridge
    cannot read: they depend on the model alone, and a control loop reads them once."""
    root = body_id(model, object, "object")
    obj = subtree(model, root)
    hand_bodies = subtree(model, body_id(model, hand, "hand")) if hand else set(range(1, model.nbody)) - obj
    if hand_bodies & obj:
        raise SceneError("hand", "the hand's subtree contains the object")
    if model.opt.cone != mujoco.mjtCone.mjCONE_ELLIPTIC:
        raise SceneError("option.cone", 'the bridge reads elliptic cones (cone="elliptic"); pyramidal: not yet')
    return Parts(root, frozenset(obj), frozenset(hand_bodies), tuple(hand_joints(model, hand_bodies)))


def read(model: mujoco.MjModel, data: mujoco.MjData, object: str, hand: str | None = None) -> Grasp:  # noqa: A002
    """The grasp of ``object`` in ``data``'s state (see :func:`spec_from_mujoco`)."""
    parts = parts_of(model, object, hand)
    return Grasp(
        parts.root, parts.bodies, parts.hand, parts.joints, tuple(touches(model, data, parts.bodies, parts.hand))
    )


def spec_from_mujoco(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    object: str,  # noqa: A002 - the issue's and MuJoCo users' word
    hand: str | None = None,
    load: Any = None,
    **fields: Any,
) -> GraspSpec:
    """The grasp of ``data``'s state as a spec (matrix form, the joints' stiffness given).

    Parameters
    ----------
    object : the grasped body; its subtree is the object.
    hand : the hand's root body; None = every body outside the object's subtree that moves.
        Contacts with bodies fixed to the world (a table, a palm welded to it) are base contacts.
    load : an extra load on the object, as the spec takes it (dict or 6-vector, about its centre
        of mass) [N, N·m], added to its weight and ``xfrc_applied``.
    fields : any other spec fields (``limits``, ``objective``, ``name``, …). ``limits`` are merged
        with the servos' torque bounds the bridge reads (``forcerange`` times ``gear``).

    Call ``mujoco.mj_forward`` (or step) first: the contacts and their forces are the state's.
    """
    grasp = read(model, data, object, hand)
    return spec_of(model, data, object, grasp, measured(model, data, grasp.contacts), load, **fields)


def spec_of(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    object: str,  # noqa: A002
    parts: Parts,
    now: Measured,
    load: Any = None,
    **fields: Any,
) -> GraspSpec:
    """:func:`spec_from_mujoco` of the object's ``parts`` and what was measured ``now`` in
    ``data``'s state (a control loop reads both once)."""
    contacts, joints = list(now.contacts), list(parts.joints)
    positions, normals = now.positions, now.normals
    reference = data.subtree_com[parts.root].copy()
    spec = {
        "name": f"mujoco-{object}",
        "description": f"MuJoCo state of body {object!r} at t = {data.time:.4g} s (graspopt.mujoco)",
        "reference_point": reference.tolist(),
        "contacts": [
            _contact_entry(model, data, t, p, n) for t, p, n in zip(contacts, positions, normals, strict=True)
        ],
        "matrices": {
            "G": grasp_matrix(positions, normals, [t.model for t in contacts], reference).tolist(),
            "J": hand_jacobian(model, data, contacts, joints, normals).tolist(),
            "joint_names": [j.name for j in joints],
            "joint_types": ["prismatic" if j.prismatic else "revolute" for j in joints],
            "joint_stiffness": [j.stiffness for j in joints],
        },
        "load": (object_load(model, data, parts.bodies, parts.root) + load_vector(load)).tolist(),
        "current_forces": now.forces.tolist(),
    }
    torques = {j.name: j.torque_bound for j in joints if j.torque_bound is not None}
    limits = {"joint_torque": torques} if torques else {}
    return parse_spec({**spec, **fields, "limits": {**limits, **fields.get("limits", {})}})


def linear_model_bounds(spec: GraspSpec) -> dict[str, Any]:
    """The small-displacement model's thresholds (docs/results.md, validity) as the displacement
    limits of ``spec``: each joint's set-point within its rotation (revolute) or translation
    (prismatic) threshold, the object's displacement within both; so that an answer to apply
    stays where the model describes the hand."""
    g = grasp_of(spec)
    rotation, translation = thresholds(g, g.matrices.length_scale)
    names = spec.joint_names
    kinds = spec.matrices.joint_types if spec.matrices is not None and spec.matrices.joint_types else None
    per_joint = {n: translation if kinds and kinds[i] == "prismatic" else rotation for i, n in enumerate(names)}
    return {"joint_displacement": per_joint, "object_displacement": {"translation": translation, "rotation": rotation}}


def within_linear_model(spec: GraspSpec) -> tuple[GraspSpec, dict[str, Any] | None]:
    """``spec`` with :func:`linear_model_bounds` where it bounds neither the joints' nor the object's
    displacement, and the bounds applied (None: the spec's own were kept)."""
    given = spec.limits
    if given.joint_displacement is not None or given.object_displacement is not None:
        return spec, None
    bounds = linear_model_bounds(spec)
    data = spec.model_dump(mode="json", exclude_none=True)
    return parse_spec(data | {"limits": data.get("limits", {}) | bounds}), bounds


def load_vector(load: Any) -> Array:
    """An extra load in either of the spec's shapes, as the 6-vector [N, N·m]."""
    if load is None:
        return np.zeros(6)
    try:
        given = Load.model_validate(load_shape(load))
    except PydanticCustomError as exc:
        raise SpecError([("load", exc.message())]) from None
    except ValidationError as exc:
        raise SpecError([(f"load.{f}" if f != "spec" else "load", m) for f, m in spec_errors(exc)]) from None
    return np.array([*given.force, *given.moment])
