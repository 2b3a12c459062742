"""The MuJoCo scenes graspopt ships (MJCF, primitives only), and the settling step before reading one.

A scene names its grasp's keyframe ``grasp``: the servos' set-points that squeeze the object.
"""

from __future__ import annotations

import warnings
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from graspopt.solver.linalg import Array
from graspopt.solver.model.errors import CreepWarning, SceneError
from graspopt.solver.model.schema import SHIPPED_ROBOT

from . import allegro
from .bridge import subtree

#: The shipped scenes: name → the grasped body.
SCENES = {"three-finger-box": "box", "parallel-jaw-soft": "box", "allegro-power": "ball", "allegro-fingertip": "ball"}
#: The scenes shipped as MJCF files: name → file.
FILES = {"three-finger-box": "three-finger-box.xml", "parallel-jaw-soft": "parallel-jaw-soft.xml"}
#: The scenes built from the shipped Allegro URDF: name → its grasp in :data:`.allegro.GRASPS`.
BUILT = {"allegro-power": "power", "allegro-fingertip": "fingertip"}
#: The keyframe a scene's grasp starts from.
GRASP_KEY = "grasp"


def scene_path(scene: str) -> Path:
    """A scene file: a shipped scene as ``graspopt:NAME``, else a path."""
    if scene.startswith(SHIPPED_ROBOT):
        name = scene.removeprefix(SHIPPED_ROBOT)
        if name not in FILES:
            raise SceneError("scene", f"no shipped scene {name!r}; shipped: {', '.join(SCENES)}")
        return Path(str(resources.files(__package__) / "scenes" / FILES[name]))
    path = Path(scene)
    if not path.is_file():
        raise SceneError("scene", f"no file {scene!r}")
    return path


def load(scene: str) -> mujoco.MjModel:
    """The model of a scene file or shipped scene."""
    built = BUILT.get(scene.removeprefix(SHIPPED_ROBOT)) if scene.startswith(SHIPPED_ROBOT) else None
    if built:
        return allegro.scene(built)
    path = scene_path(scene)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:  # MuJoCo's parser and compiler: what is wrong, then where, over lines
        lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
        raise SceneError("scene", f"{path.name}: " + "; ".join(lines)) from None


#: After the longest settling, a scene whose every point moves slower than this [m/s] creeps:
#: contacts at their friction limit let a real grasp slide this slowly for tens of seconds (an
#: Allegro power grasp of a ball, 2-4e-5 m/s after 20 s). It is read as it is, with a warning.
CREEP = 1e-4


def fastest(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[str, float]:
    """The degree of freedom that moves a point fastest: what it belongs to (``joint NAME``, or
    ``body NAME`` for an unnamed joint, a free body's) and that point's speed [m/s]. A rotation's
    point is the farthest of the geoms it turns from its axis, so that a slow turn of a long
    finger and a fast one of a small ball compare as what a contact feels."""
    if not model.nv:
        return "nothing", 0.0
    speeds = np.abs(data.qvel) * _reach(model, data)
    dof = int(np.argmax(speeds))  # the first of a tie, in MuJoCo's order
    joint = int(model.dof_jntid[dof])
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[joint]))
    return (f"joint {name}" if name else f"body {body}"), float(speeds[dof])


def _reach(model: mujoco.MjModel, data: mujoco.MjData) -> Array:
    """Per degree of freedom, the speed of its fastest point per unit of its speed: 1 for a
    translation, for a rotation the farthest geom surface from its joint's anchor [m]."""
    out = np.ones(model.nv)
    for dof in range(model.nv):
        joint = int(model.dof_jntid[dof])
        kind = model.jnt_type[joint]
        if kind == mujoco.mjtJoint.mjJNT_SLIDE or (
            kind == mujoco.mjtJoint.mjJNT_FREE and dof - model.jnt_dofadr[joint] < 3
        ):
            continue
        bodies = subtree(model, int(model.jnt_bodyid[joint]))
        geoms = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies]
        far = [np.linalg.norm(data.geom_xpos[g] - data.xanchor[joint]) + model.geom_rbound[g] for g in geoms]
        out[dof] = max(far, default=0.0)
    return out


def settle(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: str,
    shortest: float = 0.5,
    longest: float = 5.0,
    still: float = 1e-5,
    creep: float = CREEP,
) -> float:
    """Step until the scene is still: after at least ``shortest``, every joint slower than ``still``
    [m/s, rad/s] (the grasp's forces have stopped changing), at most ``longest`` simulated seconds;
    the time it took [s]. A scene whose points then all move slower than ``creep`` [m/s] is read as
    it is, with a :class:`CreepWarning` naming its fastest joint or body; one that moves faster is
    refused, naming it (the object when it is the object's)."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) < 0:
        raise SceneError("object", f"no body {body!r} in the scene")
    start = data.time
    while data.time - start < longest:
        mujoco.mj_step(model, data)
        if data.time - start >= shortest and float(np.abs(data.qvel).max(initial=0.0)) < still:
            mujoco.mj_forward(model, data)
            return float(data.time - start)
    mujoco.mj_forward(model, data)
    name, speed = fastest(model, data)
    after = f"after {longest:g} s of settling the fastest is {name}, moving a point at {speed:.2g} m/s"
    if speed < creep:
        said = f"the scene still creeps: {after} (below {creep:g} m/s); read as it is"
        warnings.warn(CreepWarning(said), stacklevel=2)
        return float(data.time - start)
    if name == f"body {body}" or (name.startswith("joint ") and _moves(model, name, body)):
        raise SceneError("object", f"{body!r} still moves: {after}: is it grasped?")
    raise SceneError("scene", f"the scene still moves: {after}: do the servos hold it?")


def _moves(model: mujoco.MjModel, joint: str, body: str) -> bool:
    """Whether the joint named ``joint NAME`` moves ``body`` itself (its own joint)."""
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint.removeprefix("joint "))
    return index >= 0 and mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[index])) == body


def initial_state(scene: str, key: str | None = GRASP_KEY) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A scene's model and its state at keyframe ``key`` (None or no such key: the model's initial
    state), not yet settled."""
    model = load(scene)
    data = mujoco.MjData(model)
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, key) if key else -1
    if index >= 0:
        mujoco.mj_resetDataKeyframe(model, data, index)
    mujoco.mj_forward(model, data)
    return model, data
