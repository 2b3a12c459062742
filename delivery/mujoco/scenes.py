"""The MuJoCo scenes graspopt ships (MJCF, primitives only), and the settling step before reading one.

A scene names its grasp's keyframe ``grasp``: the servos' set-points that squeeze the object.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
from graspopt.solver.model.errors import SceneError
from graspopt.solver.model.spec import SHIPPED_ROBOT

#: The shipped scenes: name → (file, the grasped body).
SCENES = {
    "three-finger-box": ("three-finger-box.xml", "box"),
    "parallel-jaw-soft": ("parallel-jaw-soft.xml", "box"),
}
#: The keyframe a scene's grasp starts from.
GRASP_KEY = "grasp"


def scene_path(scene: str) -> Path:
    """A scene file: a shipped scene as ``graspopt:NAME``, else a path."""
    if scene.startswith(SHIPPED_ROBOT):
        name = scene.removeprefix(SHIPPED_ROBOT)
        if name not in SCENES:
            raise SceneError("scene", f"no shipped scene {name!r}; shipped: {', '.join(SCENES)}")
        return Path(str(resources.files(__package__) / "scenes" / SCENES[name][0]))
    path = Path(scene)
    if not path.is_file():
        raise SceneError("scene", f"no file {scene!r}")
    return path


def load(scene: str) -> mujoco.MjModel:
    """The model of a scene file or shipped scene."""
    path = scene_path(scene)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:  # MuJoCo's parser and compiler: what is wrong, then where, over lines
        lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
        raise SceneError("scene", f"{path.name}: " + "; ".join(lines)) from None


def settle(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: str,
    shortest: float = 0.5,
    longest: float = 5.0,
    still: float = 1e-5,
) -> float:
    """Step until the scene is still: after at least ``shortest``, every joint slower than ``still``
    [m/s, rad/s] (the grasp's forces have stopped changing), at most ``longest`` simulated seconds;
    the time it took [s]. Refuses a grasp that does not come to rest (``body`` still moving)."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) < 0:
        raise SceneError("object", f"no body {body!r} in the scene")
    start = data.time
    while data.time - start < longest:
        mujoco.mj_step(model, data)
        if data.time - start >= shortest and float(np.abs(data.qvel).max(initial=0.0)) < still:
            mujoco.mj_forward(model, data)
            return float(data.time - start)
    raise SceneError("object", f"{body!r} still moves after {longest:g} s of settling: is it grasped?")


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
