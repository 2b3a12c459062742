"""Grasps from a MuJoCo scene, and answers checked in its physics (``graspopt[mujoco]``;
docs/mujoco.md).

    model, data = initial_state("graspopt:three-finger-box")
    settle(model, data, "box")
    spec = spec_from_mujoco(model, data, object="box")
    result = graspopt.solver.solve(spec)
    simulation = check(model, data, result, object="box")

Modules: :mod:`.bridge` (a state as a spec), :mod:`.simulation` (an answer run in the simulation: check),
:mod:`.scenes` (the shipped scenes and the settling step), :mod:`.control` (the closed loop: GraspController).
"""

from graspopt.solver.model.errors import CreepWarning

from .bridge import linear_model_bounds, spec_from_mujoco, within_linear_model
from .control import OBJECTIVES, ControlStep, GraspController
from .scenes import SCENES, initial_state, load, settle
from .simulation import Settings, check

__all__ = [
    "OBJECTIVES",
    "SCENES",
    "ControlStep",
    "CreepWarning",
    "GraspController",
    "Settings",
    "check",
    "initial_state",
    "linear_model_bounds",
    "load",
    "settle",
    "spec_from_mujoco",
    "within_linear_model",
]
