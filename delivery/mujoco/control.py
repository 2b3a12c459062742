"""A grasp held by feedback: re-solve from the measured contact forces, a trust region per step.

An open-loop answer cannot predict a many-contact grasp's tangential forces (MuJoCo's friction,
like a robot's pads, has no tangential spring), so it mispredicts which contacts slide. The
controller closes the loop the method allows: at its rate it reads the contacts and the forces
measured now (as ``current_forces``; ``G``, ``J`` and ``K`` too once the grasp has moved, see
``relinearise``), estimates the load from what it measures, solves, and moves the position
servos' set-points by the answer's ``Δq``, within a trust region so that no single step leaves
the linear model (docs/mujoco.md, the loop).

    ctl = GraspController(model, data, "ball")            # gentle: least squeeze, 0.5 N margin
    for _ in range(steps):
        ctl(model, data)                                   # before each mj_step
        mujoco.mj_step(model, data)
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from graspopt.solver.linalg import Array
from graspopt.solver.model.errors import GraspoptError, SceneError, SpecError
from graspopt.solver.model.schema import Limits, Load, Objective, load_shape
from graspopt.solver.model.spec import GraspSpec, spec_errors
from graspopt.solver.results.handle import CompiledHandle
from graspopt.solver.results.solve import solve
from pydantic import ValidationError

from .bridge import Measured, load_vector, measure, measured, object_load, parts_of, spec_of, touches
from .simulation import displacement, pose

#: The control objectives by name: gentle (the least squeeze that keeps a margin), hold (the least
#: change that keeps one), firm (the largest margin). The margin is in N.
OBJECTIVES: dict[str, dict[str, Any]] = {
    "gentle": {"kind": "min_force", "margin": 0.5},
    "hold": {"kind": "min_change", "margin": 0.5},
    "firm": {"kind": "max_margin"},
}

#: The set-points approach each answer with this part of the servos' time constant as theirs. A
#: set-point change moves a finger blocked by its contact little, so the force follows faster than
#: the free servo would; on the Allegro power grasp at 100 Hz the servos' own (a tenth of an answer
#: per step) still descended when the pushes came, the whole answer (all of it each step) lost
#: contacts, and a third (0.3 a step) held every push.
FOLLOW = 1 / 3

#: Held at the least squeeze, a gentle controller descends again only once the squeeze is this
#: fraction above it.
BAND = 0.1

#: The trust region: the largest set-point change of one control step [rad, m].
TRUST = (0.01, 0.001)


@dataclass(frozen=True)
class ControlStep:
    """What one control step read, decided and did.

    ``time`` [s]; ``status`` the solve's (``no_contact`` when the object touches nothing,
    ``solver_error`` when the step's program failed: the hand then holds still);
    ``margin`` its worst margin [N]; ``squeeze`` Σ f_n of the measured forces [N]; ``displacement``
    the object's from the controller's start, (Δr [m], Δφ [rad]); ``contacts`` their names;
    ``command`` the set-point change applied (q) [rad or m]; ``seconds`` read + solve + command [s];
    ``relinearised``: the step read the geometry afresh (``GraspController.relinearise``).
    """

    time: float
    status: str
    margin: float | None
    squeeze: float
    displacement: tuple[float, ...]
    contacts: tuple[str, ...]
    command: tuple[float, ...]
    seconds: float
    relinearised: bool = False


@dataclass
class Linearisation:
    """The grasp as a control step last read its geometry: that state's spec, where its contacts
    were and what they measured, the hand's joints ``q`` [rad or m], and a compiled handle per
    objective kind, made when first asked."""

    spec: GraspSpec
    read: Measured
    configuration: Array
    handles: dict[str, CompiledHandle] = field(default_factory=dict)

    @functools.cached_property
    def G(self) -> Array:  # noqa: N802 - the paper's name
        """The grasp matrix (6 × l) of this linearisation."""
        assert self.spec.matrices is not None
        return np.asarray(self.spec.matrices.G, dtype=float)

    def handle(self, kind: str) -> CompiledHandle:
        """The handle that solves this grasp for the objective ``kind``: the spec's, or another at
        the spec's margin (a gentle controller's hold, ``min_change``)."""
        if kind not in self.handles:
            spec, objective = self.spec, self.spec.objective
            if kind != objective.kind:
                other = type(objective).model_validate({"kind": kind, "margin": objective.margin})
                spec = spec.model_copy(update={"objective": other})
            self.handles[kind] = CompiledHandle(spec)
        return self.handles[kind]

    def drifted(self, now: Measured, configuration: Array, tolerance: tuple[float, float, Array]) -> bool:
        """Whether ``now`` is another grasp than this one: other contacts, or a normal turned, a
        contact point moved or a joint moved beyond ``tolerance`` ([rad], [m], per joint [rad or m])."""
        if now.names != self.read.names:
            return True
        turn, reach, joints = tolerance
        moved = np.linalg.norm(now.positions - self.read.positions, axis=1).max()
        cosine = np.einsum("ij,ij->i", now.normals, self.read.normals).min()
        return bool(
            moved > reach or cosine < np.cos(turn) or (np.abs(configuration - self.configuration) > joints).any()
        )


@dataclass
class GraspController:
    """Closed-loop grasp force control of ``object`` by the hand's position servos (a callable: call
    it once per simulation step, before ``mj_step``).

    Parameters
    ----------
    model, data : the scene, at the state the controller starts from.
    object : the grasped body (its subtree is the object); ``hand`` the hand's root body, as
        :func:`~graspopt.mujoco.spec_from_mujoco` takes them.
    objective : ``"gentle"`` (default), ``"hold"``, ``"firm"``, or the spec's objective form,
        e.g. ``{"kind": "min_force", "margin": 0.5}`` (margin [N]).
    limits : spec limits (the servos' torque bounds are read from the scene). The trust region is
        the program's ``limits.joint_displacement`` unless you give one; the command is clipped to
        it either way.
    rate : control steps per simulated second; None: every simulation step.
    trust : the largest set-point change of one control step, (revolute [rad], prismatic [m]).
    load : ``"measured"`` (default: the load the measured forces balance, ``−G t``, so a push is
        felt, not known), ``"model"`` (the object's weight and ``xfrc_applied``), or a load as the
        spec takes it, added to the weight.
    gain : the part of each step's answer applied; None: the control period over :data:`FOLLOW`
        of the servos' time constant, at most 1.
    relinearise : how far the grasp may move before a step reads its geometry afresh (``G``,
        ``J``, ``K``, their decomposition and the program): a normal or a hand joint turned this
        much [rad], a contact point or a slide joint moved this far [m], since it was last read;
        and whenever the contacts change. In between a step solves the last linearisation with the
        forces and the load measured now, and the feedback corrects what the drift leaves. None
        (default): the trust region's sizes, so that no answer comes from a geometry further away
        than one step's largest command; ``(0, 0)``: at every step where anything moved.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    object: str
    hand: str | None = None
    objective: str | dict[str, Any] = "gentle"
    limits: dict[str, Any] = field(default_factory=dict)
    rate: float | None = None
    trust: tuple[float, float] = TRUST
    load: Any = "measured"
    gain: float | None = None
    relinearise: tuple[float, float] | None = None
    step_times: list[float] = field(default_factory=list, init=False)
    record: list[ControlStep] = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        self._objective = OBJECTIVES[self.objective] if isinstance(self.objective, str) else self.objective
        _check(self._objective, self.limits)
        self._extra = None if self.load in ("model", "measured") else load_vector(self.load)
        # what every step's read would refuse (pyramidal cones, a joint without a servo) is refused now
        self._parts = parts_of(self.model, self.object, self.hand)
        self._root, self._bodies, self._hand = self._parts.root, self._parts.bodies, self._parts.hand
        self._joints = self._parts.joints
        self._qpos = np.array([j.qpos for j in self._joints], dtype=int)
        servos = [
            (a, gear, i) for i, j in enumerate(self._joints) for a, gear in zip(j.actuators, j.gears, strict=True)
        ]
        self._servos, self._gears, self._servo_joint = (np.array(v) for v in zip(*servos, strict=True))
        period = self.model.opt.timestep if self.rate is None else 1.0 / self.rate
        self._every = max(1, round(period / self.model.opt.timestep))
        self._gain = self.gain if self.gain is not None else self._followed()
        self._steps = 0
        self._floor: float | None = None  # the least squeeze of the start's grasp [N] (see _kind)
        self._floor_tried = False  # the floor is solved for once, at the first step that reads a grasp
        self._holding = False
        self._linear: Linearisation | None = None
        self._start = pose(self.data, self._root)
        bound = {j.name: self.trust[1] if j.prismatic else self.trust[0] for j in self._joints}
        self._trust = np.array(list(bound.values()))  # per joint, in their order [rad or m]
        turn, travel = self.trust if self.relinearise is None else self.relinearise
        self._drift = (turn, travel, np.array([travel if j.prismatic else turn for j in self._joints]))
        given = self.limits.get("joint_displacement")
        self._limits = {**self.limits, "joint_displacement": bound if given is None else given}

    def _followed(self) -> float:
        """The part of an answer one step applies: the control period over :data:`FOLLOW` of the
        servos' time constant (damping over stiffness, the slowest joint's), at most 1."""
        servos = max(float(self.model.dof_damping[j.dof]) / j.stiffness for j in self._joints)
        return min(1.0, self._every * self.model.opt.timestep / (FOLLOW * servos))

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        start = time.perf_counter()
        if self._steps % self._every == 0:
            self.record.append(self._control(model, data, start))
        self._steps += 1
        self.step_times.append(time.perf_counter() - start)

    def _control(self, model: mujoco.MjModel, data: mujoco.MjData, start: float) -> ControlStep:
        """One control step: read, solve, command (see the class)."""
        mujoco.mj_forward(model, data)  # the contacts and forces of this state
        still = np.zeros(len(self._joints))
        now = measure(model, data, self._bodies, self._hand)
        if now is None:  # no contact left: the hand holds still
            return self._step(data, "no_contact", None, 0.0, (), still, start)
        fresh = self._linear is None or self._linear.drifted(now, data.qpos[self._qpos], self._drift)
        try:
            linear = self._relinearised(model, data, now) if fresh else self._linear
        except SceneError:  # a contact the method cannot read (not penetrating): as none
            return self._step(data, "no_contact", None, 0.0, now.names, still, start, fresh)
        assert linear is not None
        squeeze = now.squeeze
        try:
            answer = linear.handle(self._kind(squeeze)).solve_arrays(self._load(model, data, linear, now), now.forces)
        except GraspoptError:  # a numerical failure of this state's program: hold still, try the next
            return self._step(data, "solver_error", None, squeeze, now.names, still, start, fresh)
        # an infeasible step moves toward the widened problem's best answer: never a frozen hand
        dq = still if answer.joint_displacement is None else answer.joint_displacement
        command = np.clip(self._gain * dq, -self._trust, self._trust)
        data.ctrl[self._servos] += self._gears * command[self._servo_joint]  # each servo is one joint's
        return self._step(data, answer.status, answer.margin, squeeze, now.names, command, start, fresh)

    def _relinearised(self, model: mujoco.MjModel, data: mujoco.MjData, now: Measured) -> Linearisation:
        """The grasp of this state read whole (its spec: :meth:`spec_now`), kept as the one the next
        steps solve until it drifts."""
        spec = self.spec_now(model, data, now)
        if not self._floor_tried and spec.objective.kind == "min_force":
            self._floor, self._floor_tried = _least_squeeze(spec, self.limits), True
        self._linear = Linearisation(spec, now, data.qpos[self._qpos].copy())
        return self._linear

    def _load(self, model: mujoco.MjModel, data: mujoco.MjData, linear: Linearisation, now: Measured) -> Array:
        """This step's load on the object [N, N·m]: the one its measured forces balance (through
        the linearisation's ``G``, so that the program's equilibrium holds them), or the model's."""
        if self.load == "measured":
            return -(linear.G @ now.forces)
        w = object_load(model, data, self._bodies, self._root)
        return w if self._extra is None else w + self._extra

    def _kind(self, squeeze: float) -> str:
        """The objective of this step. The least squeeze is the grasp's the hand has at the start
        (its ``min_force`` answer, preload included): re-solved from the forces measured later,
        ``min_force`` would go on draining the preload that slipping contacts release, down to a
        lost grasp. Once the measured squeeze [N] is at that floor, the steps hold (``min_change``,
        the same margin) until it is :data:`BAND` above it: without the band, the two objectives
        take turns step by step and the squeeze chatters."""
        kind = str(self._objective["kind"])
        if self._floor is None or kind != "min_force":
            return kind
        self._holding = squeeze <= self._floor * (1.0 + BAND if self._holding else 1.0)
        return "min_change" if self._holding else kind

    def spec_now(self, model: mujoco.MjModel, data: mujoco.MjData, now: Measured | None = None) -> GraspSpec:
        """The spec of this state (after ``mj_forward``): the contacts, the measured forces, the
        load, the objective and the trust region's bounds, before a step chooses to hold at its
        floor (``now``: the state's contacts and forces, when measured already)."""
        if now is None:
            now = measured(model, data, touches(model, data, self._bodies, self._hand))
        fields: dict[str, Any] = {"objective": self._objective, "limits": self._limits}
        extra = self.load if self._extra is not None else None
        read_now = spec_of(model, data, self.object, self._parts, now, extra, **fields)
        if self.load != "measured":
            return read_now
        assert read_now.matrices is not None and read_now.current_forces is not None
        felt = -(np.asarray(read_now.matrices.G) @ np.asarray(read_now.current_forces))
        return read_now.model_copy(update={"load": Load.model_validate(load_shape(felt.tolist()))})

    def _step(
        self, data: mujoco.MjData, status: str, margin: float | None, squeeze: float, names: tuple[str, ...],
        command: Array, start: float, fresh: bool = False,
    ) -> ControlStep:  # fmt: skip
        moved = tuple(displacement(data, self._root, self._start).tolist())
        return ControlStep(
            float(data.time), status, margin, float(squeeze), moved, names,
            tuple(command.tolist()), time.perf_counter() - start, fresh,
        )  # fmt: skip


def _check(objective: dict[str, Any], limits: dict[str, Any]) -> None:
    """Refuse, at construction and naming the field, an objective or limits no step could solve
    with (else every step would fail on them alike)."""
    for name, model, given in (("objective", Objective, objective), ("limits", Limits, limits)):
        try:
            model.model_validate(given)
        except ValidationError as exc:
            raise SpecError([(f"{name}.{f}" if f != "spec" else name, m) for f, m in spec_errors(exc)]) from None
    if objective.get("kind") == "min_force" and objective.get("margin") is None:
        raise SpecError([("objective.margin", "required for min_force")])


def _least_squeeze(spec: GraspSpec, limits: dict[str, Any]) -> float | None:
    """Σ f_n [N] of the ``min_force`` answer over the spec's contacts, preload held, under the user's
    ``limits`` (not the trust region: the floor is what the joints can reach, in any number of
    steps); None when there is none."""
    try:
        result = solve(spec.model_copy(update={"limits": type(spec.limits).model_validate(limits)}))
    except GraspoptError:
        return None
    return sum(c["normal_force"] for c in result["contacts"]) if result["status"] == "optimal" else None
