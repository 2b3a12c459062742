"""Write the Allegro hand example specs (solver/data/allegro-*.json) from the shipped URDF.

    python examples/make_allegro_specs.py

Contacts sit where the links are at the chosen configuration (a phalanx's
contact at the middle of the phalanx, a fingertip's at its tip frame, palm
contacts on the palm face); every normal points at the object's centre, the
centroid of the contacts: a sphere-like object held at those points.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
from graspopt.solver.kinematics.urdf import model_of, urdf_text

DATA = Path(__file__).resolve().parent.parent / "solver" / "data"
COMPLIANCE = {"linear": 5e-5, "angular": 0.17}


def positions(config: dict[str, float], points: list[tuple[str, str | None, list[float] | None]]) -> list[np.ndarray]:
    model = model_of(urdf_text("graspopt:allegro_right_hand"))
    data = model.createData()
    q = pin.neutral(model)
    for name, value in config.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(model, data, q)
    out = []
    for link, towards, offset in points:
        p = data.oMf[model.getFrameId(link)].translation.copy()
        if towards is not None:  # the middle of the phalanx, between its frame and the next one's
            p = 0.5 * (p + data.oMf[model.getFrameId(towards)].translation)
        if offset is not None:
            p = p + np.asarray(offset)
        out.append(p)
    return out


def spec(name: str, description: str, config: dict[str, float], points, models: list[str]) -> dict:
    ps = positions(config, points)
    centre = np.mean(ps, axis=0)
    contacts = []
    for (link, _, _), p, model in zip(points, ps, models, strict=True):
        n = centre - p
        contacts.append(
            {
                "name": f"palm{len(contacts)}" if link == "palm_link" else link.replace("link_", "l"),
                "link": None if link == "palm_link" else link,
                "position": np.round(p, 5).tolist(),
                "normal": np.round(n / np.linalg.norm(n), 5).tolist(),
                "model": model,
                "friction": 0.6,
                "torsional_friction": 0.004,
                "compliance": COMPLIANCE,
            }
        )
    return {
        "name": name,
        "description": description,
        "reference_point": np.round(centre, 5).tolist(),
        "robot": {
            "urdf": "graspopt:allegro_right_hand",
            "configuration": config,
            "joint_stiffness": 2.0,
        },
        "contacts": contacts,
        "load": {"force": [0.0, 0.0, -2.94], "moment": [0.0, 0.0, 0.0]},
        "limits": {"normal_force": [0.0, 20.0]},
    }


def _fingers(proximal: float, middle: float, distal: float) -> dict[str, float]:
    """The same flexion on the index, middle and ring fingers (joints 1–3, 5–7, 9–11) [rad]."""
    return {f"joint_{b + k}.0": v for b in (0, 4, 8) for k, v in ((1, proximal), (2, middle), (3, distal))}


CURL = _fingers(0.9, 0.8, 0.6)
PINCH = _fingers(0.5, 0.6, 0.5)
THUMB = {"joint_12.0": 1.3, "joint_13.0": 0.4, "joint_14.0": 0.6, "joint_15.0": 0.6}


def main() -> None:
    power_points = [
        ("link_1.0", "link_2.0", None),
        ("link_3.0_tip", None, None),
        ("link_5.0", "link_6.0", None),
        ("link_7.0_tip", None, None),
        ("link_9.0", "link_10.0", None),
        ("link_11.0_tip", None, None),
        ("link_14.0", "link_15.0", None),
        ("link_15.0_tip", None, None),
        ("palm_link", None, [0.02, 0.02, 0.03]),
        ("palm_link", None, [0.02, -0.02, 0.03]),
    ]
    power = spec(
        "allegro-power",
        "Allegro hand (right), power grasp: inner phalanges, fingertips and two palm contacts. "
        "The palm cannot move: the internal forces between palm contacts are preload (p > 0).",
        CURL | THUMB,
        power_points,
        ["soft_finger", "hard_finger"] * 4 + ["soft_finger", "soft_finger"],
    )
    tips = [(f"link_{k}.0_tip", None, None) for k in (3, 7, 11, 15)]
    fingertip = spec(
        "allegro-fingertip",
        "Allegro hand (right), fingertip grasp of the same kind of object: four hard-finger tips, "
        "each on a finger of four joints: every internal force is active (p = 0).",
        PINCH | THUMB,
        tips,
        ["hard_finger"] * 4,
    )
    for s in (power, fingertip):
        path = DATA / f"{s['name']}.json"
        path.write_text(json.dumps(s, indent=2) + "\n")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
