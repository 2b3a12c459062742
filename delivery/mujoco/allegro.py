"""The Allegro-class scenes: the shipped Allegro URDF compiled by MuJoCo, with servos and a ball.

MuJoCo compiles the URDF's collision primitives (a box per link, a sphere per fingertip); the
meshes it names are visual only and are discarded. This module adds what a simulation needs and
the URDF does not say: position servos of the published gains, the published contact options,
a free ball, and the grasp's keyframe. The hand is the world frame and the palm faces up (gravity
along the palm's −x), so the ball rests in it.

The keyframe ``grasp`` is what closing the hand on the ball gives: weightless, the servos'
set-points ramp from open to the grasp's closing angles, then gravity is switched on and the
scene settles. It is computed when a scene is first built (about a second) and kept.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources

import mujoco
import numpy as np
from graspopt.solver.linalg import Array

#: The servos' gain [N·m/rad] and the joints' damping [N·m·s/rad], as published for MuJoCo.
KP, DAMPING = 10.0, 1.0
#: Sliding, torsional and rolling friction of every geom (MuJoCo's three coefficients).
FRICTION = (1.0, 0.005, 0.0001)
#: The ball's mass [kg].
BALL_MASS = 0.12
#: The palm's front face, x in the hand's frame [m] (the palm box's centre plus its half depth).
PALM_FACE = -0.0093 + 0.0204
#: Gravity in the hand's frame [m/s²]: the palm facing up (into the palm), or the fingers up.
PALM_UP, FINGERS_UP = (-9.81, 0.0, 0.0), (0.0, 0.0, -9.81)


@dataclass(frozen=True)
class Grasp:
    """A grasp to close: the ball (radius [m], centre [m]), the set-points to close to [rad]:
    each finger's three flexions (``joint_1`` … ``joint_3`` of the index, the same for the middle
    and ring fingers), the thumb's four joints and the spread (the index and ring fingers turned
    toward the middle one), and gravity [m/s²]."""

    radius: float
    centre: tuple[float, float, float]
    flexion: tuple[float, float, float]
    thumb: tuple[float, float, float, float]
    spread: float = 0.0
    gravity: tuple[float, float, float] = PALM_UP

    def setpoints(self) -> dict[str, float]:
        out = {f"joint_{4 * k + 1 + i}.0": v for k in range(3) for i, v in enumerate(self.flexion)}
        spread = {"joint_0.0": -self.spread, "joint_8.0": self.spread}
        return out | spread | {f"joint_{12 + i}.0": v for i, v in enumerate(self.thumb)}


#: The shipped grasps: a power grasp (palm, inner links, fingertips, the thumb's base) and a
#: fingertip grasp (the four tips only: every internal force is active, p = 0).
GRASPS = {
    "power": Grasp(0.04, (PALM_FACE + 0.0405, 0.0, -0.01), (1.2, 1.3, 1.0), (1.3, 0.8, 0.9, 0.9)),
    "fingertip": Grasp(0.035, (0.095, 0.005, 0.03), (0.6, 0.7, 0.6), (1.3, 0.5, 0.8, 0.8), 0.3, FINGERS_UP),
}
#: The flexion joints: each finger's three and the thumb's last two (their servos share the names).
FLEXION = tuple(f"joint_{i}.0" for i in (1, 2, 3, 5, 6, 7, 9, 10, 11, 14, 15))
#: Seconds of the closing ramp, of weightless holding after it, and of settling with gravity.
RAMP, HOLD, SETTLE = 2.0, 1.0, 2.0


def hand() -> mujoco.MjSpec:
    """The Allegro hand as MuJoCo compiles the shipped URDF, with position servos on every joint,
    the published contact options and no self-collision (hand geoms touch only the object)."""
    path = resources.files("graspopt.solver.data") / "robots" / "allegro_right_hand.urdf"
    spec = mujoco.MjSpec.from_file(str(path))
    spec.compiler.balanceinertia = True  # the URDF's distal inertias break A + B >= C
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    spec.option.noslip_iterations = 100
    spec.visual.headlight.ambient = (0.4, 0.4, 0.4)
    for joint in spec.joints:
        joint.damping = (DAMPING, 0.0, 0.0)
        joint.frictionloss = 0.0  # the URDF's 10 N·m of dry friction would hold every servo still
        servo = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        servo.set_to_position(kp=KP)
        servo.ctrlrange, servo.ctrllimited = joint.range, 1
    for body in spec.bodies:  # a geom is named for its URDF link (palm_link, link_3.0_tip)
        for geom in body.geoms:
            geom.name = body.name
            geom.friction, geom.contype, geom.conaffinity = FRICTION, 1, 0
            geom.rgba = (0.35, 0.37, 0.42, 1.0)
    return spec


def with_ball(spec: mujoco.MjSpec, grasp: Grasp) -> mujoco.MjSpec:
    """``spec`` with a free ball ``ball`` at the grasp's centre."""
    ball = spec.worldbody.add_body(name="ball", pos=grasp.centre)
    ball.add_freejoint()
    ball.add_geom(
        name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(grasp.radius, 0, 0), mass=BALL_MASS,
        friction=FRICTION, contype=1, conaffinity=1, rgba=(0.9, 0.5, 0.2, 1.0),
    )  # fmt: skip
    spec.worldbody.add_light(pos=(0.4, 0.0, 0.3), dir=(-1.0, 0.0, -0.5))
    spec.option.gravity = grasp.gravity
    return spec


def closed(model: mujoco.MjModel, grasp: Grasp) -> mujoco.MjData:
    """The state of closing the hand on the ball (see the module)."""
    data = mujoco.MjData(model)
    names = [model.actuator(a).name for a in range(model.nu)]
    target = np.array([grasp.setpoints().get(name, 0.0) for name in names])
    steps = round(RAMP / model.opt.timestep)
    gravity = model.opt.gravity.copy()
    model.opt.gravity[:] = 0.0
    for step in range(steps + round(HOLD / model.opt.timestep)):
        data.ctrl[:] = target * min(1.0, step / steps)
        mujoco.mj_step(model, data)
    model.opt.gravity[:] = gravity
    for _ in range(round(SETTLE / model.opt.timestep)):
        mujoco.mj_step(model, data)
    return data


def scene(name: str) -> mujoco.MjModel:
    """The Allegro scene ``name`` (a key of :data:`GRASPS`), keyframe ``grasp`` included."""
    spec = with_ball(hand(), GRASPS[name])
    qpos, qvel, ctrl = _closed_state(name)
    spec.add_key(name="grasp", qpos=qpos, qvel=qvel, ctrl=ctrl)
    return spec.compile()


@functools.cache
def _closed_state(name: str) -> tuple[Array, Array, Array]:
    """The state of closing the hand on the ball, once per process: (qpos, qvel, ctrl)."""
    grasp = GRASPS[name]
    data = closed(with_ball(hand(), grasp).compile(), grasp)
    return data.qpos.copy(), data.qvel.copy(), data.ctrl.copy()
