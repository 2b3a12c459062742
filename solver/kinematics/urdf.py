"""The URDF form of a spec: the hand Jacobian from pinocchio (optional: ``graspopt[urdf]``).

A spec gives ``robot = {urdf, configuration, base_link, joint_stiffness,
actuated}`` and contacts that name URDF links, with positions and normals in
the base frame at that configuration. ``J`` has the rows of docs/method.md, conventions: for a
contact on link ``L`` at ``c``, the link point's displacement per joint is
``(v_L − (c − o_L) × ω_L, ω_L)`` from ``L``'s frame Jacobian (world-aligned),
reduced by the contact model's selection, so the URDF form feeds the same
decomposition and optimiser as the geometry form.

``urdf`` is the URDF text, ``graspopt:NAME`` for a robot shipped in
``solver/data/robots``, or a file path, which only :func:`solver.parse_spec`
(the Python API and the CLI) reads: a spec validated without that context
(the service's request bodies) cannot make the process read its files.
"""

from __future__ import annotations

import difflib
import functools
import re
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..linalg import Array
from ..model.errors import URDFError
from ..model.schema import SHIPPED_ROBOT
from .urdf_scan import scan

if TYPE_CHECKING:
    from ..model.schema import Robot
    from ..model.spec import GraspSpec

SHIPPED = SHIPPED_ROBOT
SUPPORTED = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
SUPPORTED |= {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
SUPPORTED |= {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}


def _pinocchio() -> Any:
    try:
        import pinocchio
    except ImportError as exc:  # say why: installed but broken (a missing system library) reads differently
        raise URDFError(
            "robot", f"the URDF form needs pinocchio (pip install 'graspopt[urdf]'); importing it failed: {exc}"
        ) from None
    return pinocchio


def urdf_text(urdf: str, allow_paths: bool = False) -> str:
    """The URDF text of ``robot.urdf`` (text, ``graspopt:NAME`` or, if allowed, a path)."""
    if "<robot" in urdf:
        return urdf
    if urdf.startswith(SHIPPED):
        name = urdf[len(SHIPPED) :]
        res = resources.files("graspopt.solver.data").joinpath("robots", f"{name}.urdf")
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or not res.is_file():
            raise URDFError("robot.urdf", f"no shipped robot {name!r}; shipped: {', '.join(shipped_robots())}")
        return res.read_text()
    if not allow_paths:
        raise URDFError("robot.urdf", "give the URDF text or a shipped robot (graspopt:NAME), not a file path")
    try:
        return open(urdf, encoding="utf-8").read()
    except OSError as exc:
        shipped = shipped_robots()
        hint = (
            f"; the shipped robot is {SHIPPED}{urdf}"
            if urdf in shipped
            else f" (a shipped robot is {SHIPPED}NAME, shipped: {', '.join(shipped)})"
        )
        raise URDFError("robot.urdf", f"{urdf}: {exc.strerror or exc}{hint}") from None


def shipped_robots() -> list[str]:
    files = resources.files("graspopt.solver.data").joinpath("robots").iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".urdf"))


@functools.lru_cache(maxsize=32)
def model_of(text: str) -> Any:
    """The pinocchio model of a URDF text (cached: parsing costs milliseconds).

    The text is scanned first (:mod:`solver.kinematics.urdf_scan`): nothing the scan refuses
    reaches pinocchio's parser.
    """
    found = scan(text)
    if found.mimic:
        raise URDFError("robot.urdf", f"mimic joints are not supported: {', '.join(found.mimic)}")
    pin = _pinocchio()
    try:
        model = pin.buildModelFromXML(text)
    except Exception as exc:  # noqa: BLE001 - the parser's failures are the URDF's
        if not str(exc).strip():
            raise URDFError("robot.urdf", "not a valid URDF") from None
        raise URDFError("robot.urdf", f"not a valid URDF: {str(exc).strip().splitlines()[0]}") from None
    for i in range(1, model.njoints):
        kind = model.joints[i].shortname()
        if kind not in SUPPORTED:
            raise URDFError(
                "robot.urdf", f"joint {model.names[i]!r} is {kind}: only revolute, continuous and prismatic"
            )
    return model


@dataclass(frozen=True)
class Kinematics:
    """What the spec needs of the robot: names, and the link-point displacement maps.

    ``position``, ``lower`` and ``upper`` are per actuated joint [rad or m]: its
    value at the configuration and its URDF position limits (±inf where the
    URDF has none, as for continuous joints).
    """

    model: Any
    joint_names: tuple[str, ...]  # actuated, in model order
    columns: NDArray[np.intp]  # their velocity indices
    q: Array
    prismatic: Array  # (n_actuated,) bool
    position: Array
    lower: Array
    upper: Array
    text: str  # the URDF it was read from


#: pinocchio's stand-in for "no limit" is the largest double; anything this large is none.
_NO_LIMIT = 1e10


def _joint_limits(model: Any, q: Array, names: tuple[str, ...]) -> tuple[Array, Array, Array, Array]:
    """Per joint of ``names``: prismatic?, current value, URDF lower and upper limits."""
    prismatic, position, lower, upper = [], [], [], []
    for name in names:
        j = model.joints[model.getJointId(name)]
        prismatic.append(j.shortname().startswith("JointModelP"))
        if j.nq != 1:  # continuous: (cos, sin), no position limits
            position.append(0.0)
            lower.append(-np.inf)
            upper.append(np.inf)
            continue
        lo, hi = float(model.lowerPositionLimit[j.idx_q]), float(model.upperPositionLimit[j.idx_q])
        position.append(float(q[j.idx_q]))
        lower.append(lo if np.isfinite(lo) and abs(lo) < _NO_LIMIT else -np.inf)
        upper.append(hi if np.isfinite(hi) and abs(hi) < _NO_LIMIT else np.inf)
    return np.array(prismatic, dtype=bool), np.array(position), np.array(lower), np.array(upper)


#: A configuration this far past a limit [rad or m] is round-off of one typed at it.
LIMIT_SLACK = 1e-9


@dataclass(frozen=True)
class Options:
    """Where the caller sets what a message names: a spec's fields, or a command's options."""

    configuration: str = "robot.configuration"
    ignore_limits: str = "set robot.joint_limits to ignore"


SPEC_FIELDS = Options()


def _within_limits(model: Any, q: Array, movable: list[str], given: dict[str, float], said: Options) -> None:
    """Refuse a configuration outside a joint's URDF limits, naming each such joint, its range and
    the fix: a joint left out is at 0, which can lie outside (the Allegro thumb's lower limit is
    0.263 rad)."""
    outside = []
    for name in movable:
        j = model.joints[model.getJointId(name)]
        if j.nq != 1:  # continuous: no limits
            continue
        lo, hi, value = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q], q[j.idx_q]
        if not lo - LIMIT_SLACK <= value <= hi + LIMIT_SLACK:
            unit = "m" if j.shortname().startswith("JointModelP") else "rad"
            left_out = "" if name in given else f" (left out of {said.configuration}, so 0)"
            nearest = float(min(max(value, lo), hi))
            outside.append((name, f"{value:.6g} {unit}{left_out} is outside [{lo:.6g}, {hi:.6g}] {unit}", nearest))
    if outside:
        first = outside[0][0]
        within = ", ".join(f'"{n}": {v:.6g}' for n, _, v in outside)
        raise URDFError(
            f"robot.configuration.{first}",
            "outside the URDF's joint limits: "
            + "; ".join(f"{n} {m}" for n, m, _ in outside)
            + f". Give values within them in {said.configuration} (e.g. {{{within}}}), or {said.ignore_limits}",
        )


def link_frame(model: Any, link: str, field: str) -> int:
    pin = _pinocchio()
    if not model.existFrame(link, pin.FrameType.BODY):
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        close = difflib.get_close_matches(link, links, n=3)
        maybe = f"did you mean {' or '.join(map(repr, close))}? " if close else ""
        raise URDFError(field, f"no link {link!r} in the URDF; {maybe}`graspopt links URDF` lists them")
    return model.getFrameId(link, pin.FrameType.BODY)


def kinematics(robot: Robot, allow_paths: bool = False, said: Options = SPEC_FIELDS) -> Kinematics:
    """Check the robot part of a spec against its URDF and set the configuration (``said``: how
    messages name the fields, a spec's or a command's)."""
    pin = _pinocchio()
    text = urdf_text(robot.urdf, allow_paths)
    model = model_of(text)
    movable = [model.names[i] for i in range(1, model.njoints)]
    q = pin.neutral(model)
    for name, value in robot.configuration.items():
        if not model.existJointName(name):
            raise URDFError(f"robot.configuration.{name}", f"no joint {name!r} in the URDF")
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:  # continuous: (cos, sin)
            q[j.idx_q : j.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            q[j.idx_q] = value
    if robot.joint_limits == "enforce":
        _within_limits(model, q, movable, robot.configuration, said)
    actuated = robot.actuated if robot.actuated is not None else movable
    for i, name in enumerate(actuated):
        if name not in movable:
            raise URDFError(f"robot.actuated[{i}]", f"no movable joint {name!r} in the URDF")
    if isinstance(robot.joint_stiffness, dict):
        for name in robot.joint_stiffness:
            if name not in actuated:
                raise URDFError(f"robot.joint_stiffness.{name}", f"{name!r} is not an actuated joint")
        missing = [n for n in actuated if n not in robot.joint_stiffness]
        if missing:
            raise URDFError("robot.joint_stiffness", f"no stiffness for {', '.join(missing)}")
    ordered = tuple(n for n in movable if n in set(actuated))
    columns = np.array([model.joints[model.getJointId(n)].idx_v for n in ordered], dtype=np.intp)
    if robot.base_link is not None:
        fid = link_frame(model, robot.base_link, "robot.base_link")
        if model.frames[fid].parentJoint != 0:
            raise URDFError(
                "robot.base_link", f"{robot.base_link!r} moves with the joints: give a link fixed to the root"
            )
    return Kinematics(model, ordered, columns, q, *_joint_limits(model, q, ordered), text)


def link_frames(robot: Robot, allow_paths: bool = False, said: Options = SPEC_FIELDS) -> list[dict[str, Any]]:
    """Every link's frame at ``robot.configuration``, in the frame of a spec's positions (``robot.base_link``,
    or the root), in the URDF's order: ``link``, ``position`` [m] and ``rotation`` (3 × 3 rows: the
    link's x, y, z axes are its columns), ``quaternion`` ``[w, x, y, z]``. Contacts placed at a
    link's frame or along its axes need no forward kinematics of the user's own."""
    pin = _pinocchio()
    kin = kinematics(robot, allow_paths, said)
    model, data = kin.model, kin.model.createData()
    pin.framesForwardKinematics(model, data, kin.q)
    base = _base_placement(robot, model, data)
    out = []
    for k, frame in enumerate(model.frames):
        if frame.type != pin.FrameType.BODY:
            continue
        placed = base.actInv(data.oMf[k])
        q = pin.Quaternion(placed.rotation)
        out.append(
            {
                "link": frame.name,
                "position": placed.translation.tolist(),
                "rotation": placed.rotation.tolist(),
                "quaternion": [q.w, q.x, q.y, q.z],
            }
        )
    return out


def _base_placement(robot: Robot | None, model: Any, data: Any) -> Any:
    """The placement (SE3) of the frame of a spec's positions and normals: ``robot.base_link``, or the root."""
    pin = _pinocchio()
    if robot is None or robot.base_link is None:
        return pin.SE3.Identity()
    return data.oMf[link_frame(model, robot.base_link, "robot.base_link")]


def link_point_jacobians(spec: GraspSpec, kin: Kinematics) -> list[Array]:
    """``D_i`` (6 × q) per contact, in the base frame: (linear [m], angular [rad]) per joint."""
    pin = _pinocchio()
    model = kin.model
    data = model.createData()
    pin.computeJointJacobians(model, data, kin.q)
    pin.updateFramePlacements(model, data)
    base = _base_placement(spec.robot, model, data)
    R, origin = base.rotation, base.translation
    out = []
    for i, c in enumerate(spec.contacts):
        if c.link is None:
            out.append(np.zeros((6, len(kin.columns))))
            continue
        fid = link_frame(model, c.link, f"contacts[{i}].link")
        # with one velocity pinocchio returns a flat 6-vector: shape it (6, nv) before picking columns
        J6 = np.asarray(pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
        J6 = J6.reshape(6, model.nv)[:, kin.columns]
        point = origin + R @ np.asarray(c.position)  # world
        arm = point - data.oMf[fid].translation
        lin = J6[:3] - np.cross(arm, J6[3:].T).T  # v − (c − o) × ω, column by column
        out.append(np.vstack([R.T @ lin, R.T @ J6[3:]]))
    return out


def joint_stiffness(robot: Robot, names: tuple[str, ...]) -> Array:
    """Servo stiffness per actuated joint [N·m/rad or N/m]."""
    k = robot.joint_stiffness
    if isinstance(k, dict):
        return np.array([k[n] for n in names], dtype=float)
    return np.full(len(names), float(k))  # type: ignore[arg-type]


def joint_positions(spec: GraspSpec, kin: Kinematics) -> tuple[list[str], Array, list[int]]:
    """Every movable joint's name, origin [m] (in the frame of the spec's positions, ``robot.base_link``)
    and parent (an index into the same list, −1 for the root), at the spec's configuration."""
    pin = _pinocchio()
    model = kin.model
    data = model.createData()
    pin.forwardKinematics(model, data, kin.q)
    pin.updateFramePlacements(model, data)
    inverse = _base_placement(spec.robot, model, data).inverse()
    names = [model.names[i] for i in range(1, model.njoints)]
    origins = np.array([(inverse * data.oMi[i]).translation for i in range(1, model.njoints)]).reshape(-1, 3)
    parents = [int(model.parents[i]) - 1 for i in range(1, model.njoints)]
    return names, origins, parents
