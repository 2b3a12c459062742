"""Random grasps for the benchmarks and the tests: fingers around a sphere."""

from __future__ import annotations

from typing import Any

import numpy as np


def random_grasp(n_contacts: int, seed: int = 0) -> dict[str, Any]:
    """Fingers of three revolute joints around a sphere (r = 50 mm), soft and hard
    fingertip and phalanx contacts, some on the palm; the object's weight as load."""
    rng = np.random.default_rng(seed)
    n_fingers = max(1, n_contacts // 3)
    joints = []
    for f in range(n_fingers):
        axis = rng.normal(size=3)
        base = 0.09 * rng.normal(size=3) / 1.7
        for k in range(3):
            joints.append(
                {
                    "name": f"f{f}j{k}",
                    "axis": axis.tolist(),
                    "origin": (base * (1 - 0.25 * k)).tolist(),
                    "parent": f"f{f}j{k - 1}" if k else None,
                    "stiffness": 5.73,
                }
            )
    contacts = []
    for i in range(n_contacts):
        p = rng.normal(size=3)
        p *= 0.05 / np.linalg.norm(p)
        link = None if i % 5 == 4 else f"f{i % n_fingers}j{min(2, i // n_fingers)}"
        contacts.append(
            {
                "name": f"c{i}",
                "link": link,
                "position": p.tolist(),
                "normal": (-p / 0.05).tolist(),
                "model": "soft_finger" if i % 2 else "hard_finger",
                "friction": 0.6,
                "torsional_friction": 0.005,
                "compliance": {"linear": 5e-5, "angular": 0.17},
            }
        )
    return {
        "name": f"random-{n_contacts}",
        "joints": joints,
        "contacts": contacts,
        "load": {"force": [0.0, 0.0, -9.81]},
        "limits": {"normal_force": [0.0, 100.0]},
    }
