"""Hypothesis strategies: random grasps with random limb trees, and scene transforms."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from hypothesis import strategies as st

MODELS = ["frictionless", "hard_finger", "soft_finger", "complete"]


def edited(spec: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A copy of ``spec`` with one field replaced; ``path`` like ``contacts.1.normal``."""
    out = copy.deepcopy(spec)
    node = out
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return out


def _vec(draw: st.DrawFn, lo: float, hi: float) -> list[float]:
    # On a 1/1000 grid of the range: realistic data, and no values that sit on the
    # rank tolerance (1e-9 arms, 1e-162 offsets), whose rank is a matter of taste.
    return [lo + (hi - lo) * draw(st.integers(0, 1000)) / 1000 for _ in range(3)]


def _direction(draw: st.DrawFn) -> list[float]:
    while True:
        v = _vec(draw, -1.0, 1.0)
        if np.linalg.norm(v) > 0.2:
            return v


def _log_uniform(draw: st.DrawFn, lo: float, hi: float) -> float:
    return float(lo * (hi / lo) ** (draw(st.integers(0, 100)) / 100))


@st.composite
def grasp_specs(draw: st.DrawFn, max_contacts: int = 6, max_joints: int = 6) -> dict[str, Any]:
    """A geometry-form spec: a random joint forest and contacts on random links or the base."""
    n_joints = draw(st.integers(0, max_joints))
    joints = []
    for i in range(n_joints):
        parent = draw(st.sampled_from([None] + [f"j{k}" for k in range(i)]))
        kind = draw(st.sampled_from(["revolute", "revolute", "prismatic"]))
        joints.append(
            {
                "name": f"j{i}",
                "type": kind,
                "axis": _direction(draw),
                "origin": _vec(draw, -0.1, 0.1),
                "parent": parent,
                "stiffness": _log_uniform(draw, 1.0, 100.0) * (1.0 if kind == "revolute" else 1000.0),
            }
        )
    contacts = []
    for i in range(draw(st.integers(1, max_contacts))):
        model = draw(st.sampled_from(MODELS))
        contacts.append(
            {
                "name": f"c{i}",
                "link": draw(st.sampled_from([None] + [j["name"] for j in joints])),
                "position": _vec(draw, -0.05, 0.05),
                "normal": _direction(draw),
                "model": model,
                "friction": _log_uniform(draw, 0.2, 1.0),
                "torsional_friction": _log_uniform(draw, 0.001, 0.01),
                "compliance": {
                    "linear": _log_uniform(draw, 1e-5, 1e-4),
                    "angular": _log_uniform(draw, 0.05, 0.5),
                },
            }
        )
    return {
        "name": "random",
        "reference_point": _vec(draw, -0.02, 0.02),
        "joints": joints,
        "contacts": contacts,
        "load": {"force": _vec(draw, -10.0, 10.0), "moment": _vec(draw, -0.1, 0.1)},
    }


@st.composite
def objectives(draw: st.DrawFn) -> dict[str, Any]:
    """Any objective: a kind, and the margin and norm where the kind takes them."""
    kind = draw(st.sampled_from(["max_margin", "min_force", "min_effort", "min_change"]))
    objective: dict[str, Any] = {"kind": kind}
    if kind != "max_margin":
        objective["margin"] = draw(st.sampled_from([0.0, 0.5]))
    if kind == "min_force":
        objective["norm"] = draw(st.sampled_from(["normal_sum", "squared"]))
    return objective


@st.composite
def fingertip_specs(draw: st.DrawFn, fingers: int = 5) -> dict[str, Any]:
    """Soft fingertips on a sphere of 3 cm about the origin, normals inward (tilted by up to
    ~0.3 rad), each on its own two-joint finger, under a random load: most such grasps need
    friction, and some only torsion."""
    joints, contacts = [], []
    for i in range(fingers):
        p = np.array(_direction(draw))
        p = 0.03 * p / np.linalg.norm(p)
        normal = -p / 0.03 + 0.3 * np.array(_vec(draw, -1.0, 1.0))
        for k, parent in ((0, None), (1, f"f{i}j0")):
            joints.append({"name": f"f{i}j{k}", "axis": _direction(draw), "origin": (p * (2 - k)).tolist(),
                           "parent": parent, "stiffness": _log_uniform(draw, 1.0, 100.0)})  # fmt: skip
        contacts.append(
            {
                "name": f"c{i}",
                "link": f"f{i}j1",
                "position": p.tolist(),
                "normal": (normal / np.linalg.norm(normal)).tolist(),
                "model": "soft_finger",
                "friction": _log_uniform(draw, 0.2, 1.0),
                "torsional_friction": _log_uniform(draw, 0.001, 0.01),
                "compliance": {"linear": 1e-4, "angular": 0.1},
            }
        )
    return {
        "name": "fingertips",
        "joints": joints,
        "contacts": contacts,
        "load": {"force": _vec(draw, -10.0, 10.0), "moment": _vec(draw, -0.2, 0.2)},
        "limits": {"normal_force": [0.0, draw(st.sampled_from([20.0, 50.0, None]))]},
    }


@st.composite
def redundant_specs(draw: st.DrawFn) -> dict[str, Any]:
    """Fingertips on a wrist of two revolute joints, each finger of two or three joints, with a
    random objective and contact models: turning the wrist carries the object rigidly, so the
    joints are redundant for the task (r ≥ 1), and five fingertips leave no motion unresisted."""
    spec = draw(fingertip_specs())
    wrist = [{"name": f"w{k}", "axis": _direction(draw), "origin": _vec(draw, -0.1, 0.1),
              "parent": "w0" if k else None, "stiffness": _log_uniform(draw, 10.0, 100.0)} for k in range(2)]  # fmt: skip
    for j in spec["joints"]:
        if j["parent"] is None:
            j["parent"] = "w1"
    if draw(st.booleans()):  # a third joint on the first finger, between its two
        spec["joints"].append({"name": "f0j2", "axis": _direction(draw), "origin": [0.0, 0.0, 0.0],
                               "parent": "f0j0", "stiffness": 20.0})  # fmt: skip
    spec["joints"] = wrist + spec["joints"]
    for c in spec["contacts"]:
        c["model"] = draw(st.sampled_from(["hard_finger", "soft_finger"]))
    spec["objective"] = draw(objectives())
    spec["limits"]["normal_force"] = [0.0, draw(st.sampled_from([20.0, 50.0]))]
    return spec


def in_millimetres(spec: dict[str, Any]) -> dict[str, Any]:
    """The same scene with every length in mm (so moments in N·mm)."""
    s = copy.deepcopy(spec)
    k = 1000.0
    s["reference_point"] = [k * x for x in s["reference_point"]]
    for j in s["joints"]:
        j["origin"] = [k * x for x in j["origin"]]
        j["stiffness"] *= k if j["type"] == "revolute" else 1.0 / k
    for c in s["contacts"]:
        c["position"] = [k * x for x in c["position"]]
        c["torsional_friction"] *= k
        c["compliance"] = {"linear": c["compliance"]["linear"] * k, "angular": c["compliance"]["angular"] / k}
    s["load"]["moment"] = [k * x for x in s["load"]["moment"]]
    return s


def rotated(spec: dict[str, Any], R: np.ndarray) -> dict[str, Any]:
    """The same scene rotated by ``R`` about the world origin."""
    s = copy.deepcopy(spec)

    def rot(v: list[float]) -> list[float]:
        return (R @ np.asarray(v)).tolist()

    s["reference_point"] = rot(s["reference_point"])
    for j in s["joints"]:
        j["origin"], j["axis"] = rot(j["origin"]), rot(j["axis"])
    for c in s["contacts"]:
        c["position"], c["normal"] = rot(c["position"]), rot(c["normal"])
    s["load"] = {"force": rot(s["load"]["force"]), "moment": rot(s["load"]["moment"])}
    return s


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    """A random proper rotation matrix."""
    q = np.array([draw(st.floats(-1.0, 1.0, allow_subnormal=False)) for _ in range(4)])
    if np.linalg.norm(q) < 0.1:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@st.composite
def solve_specs(draw: st.DrawFn, max_contacts: int = 6) -> dict[str, Any]:
    """A random grasp with random limits, objective and friction model."""
    spec = draw(grasp_specs(max_contacts=max_contacts))
    q = len(spec["joints"])
    spec["limits"] = {
        "normal_force": [0.0, draw(st.sampled_from([20.0, 100.0]))],
        "joint_torque": draw(st.sampled_from([None, 5.0])) if q else None,
    }
    spec["objective"] = draw(objectives())
    if draw(st.booleans()):
        spec["friction_model"] = {"kind": "pyramid", "facets": draw(st.sampled_from([4, 8]))}
    return spec


def opposed_frictionless(force: list[float]) -> dict[str, Any]:
    """Two frictionless palm contacts pressing along ±y at y = ∓5 cm, under a load ``force`` [N]."""
    return opposed(force)


def opposed(
    force: list[float], model: str = "frictionless", half_width: float = 0.05, names: tuple[str, str] = ("a", "b")
) -> dict[str, Any]:
    """Two contacts of ``model`` (friction 0.5 where it has one) pressing along ±y at
    y = ∓``half_width`` [m], under a load ``force`` [N]."""
    contact: dict[str, Any] = {"link": None, "model": model, "compliance": {"linear": 1e-4, "angular": 0.1}}
    if model != "frictionless":
        contact["friction"] = 0.5
    return {
        "contacts": [
            contact | {"name": names[0], "position": [0, -half_width, 0], "normal": [0, 1, 0]},
            contact | {"name": names[1], "position": [0, half_width, 0], "normal": [0, -1, 0]},
        ],
        "load": {"force": force},
    }
