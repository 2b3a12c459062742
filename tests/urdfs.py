"""URDFs the tests write: chains of joints, and the paper's 4.1 contacts put on such a robot."""

from __future__ import annotations

from graspopt.solver.model.examples import example


def chain(n: int, kind: str = "fixed") -> str:
    """A chain of ``n`` joints of one kind (links l0 … ln), each about x within ±1."""
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="{kind}"><parent link="l{i}"/><child link="l{i + 1}"/><axis xyz="1 0 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for i in range(n)
    )
    return f'<robot name="r">{links}{joints}</robot>'


def on_robot(urdf: str, link: str | None = None) -> dict:
    """The paper's 4.1 spec on a URDF robot: every contact on the base, the first on ``link``."""
    spec = example("paper-4.1")
    del spec["joints"]
    spec["robot"] = {"urdf": urdf, "joint_stiffness": 5.0}
    for c in spec["contacts"]:
        c["link"] = None
    spec["contacts"][0]["link"] = link
    return spec
