"""Write the MuJoCo scenes' example specs (solver/data/mujoco-*.json) from the shipped scenes.

    python examples/make_mujoco_specs.py

Each scene is settled from its "grasp" keyframe and read by graspopt.mujoco, with the servos'
torques bounded below their force range (a servo at its limit is no spring: docs/mujoco.md).
tests/test_mujoco.py holds the shipped files to what this writes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from graspopt.mujoco import SCENES, initial_state, settle, spec_from_mujoco

DATA = Path(__file__).resolve().parent.parent / "solver" / "data"
#: The servos' torque bounds the examples take [N·m or N]: below the scenes' force ranges.
TORQUE_BOUNDS = {"three-finger-box": 0.25, "parallel-jaw-soft": 5.0}
DESCRIPTIONS = {
    "three-finger-box": "MuJoCo's three-finger fingertip grasp of a 0.1 kg box (graspopt:three-finger-box), "
    "settled and read by graspopt mujoco: one finger against two on the box's x faces, hard fingertips.",
    "parallel-jaw-soft": "MuJoCo's parallel jaw with soft-finger pads on a 0.1 kg box (graspopt:parallel-jaw-soft), "
    "settled and read by graspopt mujoco: the torsion pair is preload no servo changes.",
}


def example_of(scene: str) -> dict[str, Any]:
    """The spec of a shipped scene's settled grasp, as the example file holds it."""
    model, data = initial_state(f"graspopt:{scene}")
    body = SCENES[scene]
    settle(model, data, body)
    spec = spec_from_mujoco(
        model,
        data,
        body,
        name=f"mujoco-{scene}",
        description=DESCRIPTIONS[scene],
        limits={"joint_torque": TORQUE_BOUNDS[scene]},
    )
    return spec.model_dump(mode="json", exclude_unset=True)


if __name__ == "__main__":
    for scene in SCENES:
        path = DATA / f"mujoco-{scene}.json"
        path.write_text(json.dumps(example_of(scene), indent=1) + "\n", encoding="utf-8")
        print(f"wrote {path.relative_to(DATA.parent.parent)}")
