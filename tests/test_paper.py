"""The paper's examples (docs/method.md, the paper's examples): the table of (e, p) and the Jacobian of 4.1."""

from __future__ import annotations

import numpy as np
import pytest
from graspopt.solver import SpecError, analyse, decompose, grasp_matrices, parse_spec
from graspopt.solver.model.examples import example, example_names

A = 0.01  # the paper's length a [m]


@pytest.mark.parametrize(
    ("name", "q", "e", "p"),
    [("paper-4.1", 1, 1, 5), ("paper-4.2", 2, 2, 4), ("paper-4.3", 3, 2, 4), ("paper-4.4", 3, 3, 3)],
)
def test_the_papers_table(name, q, e, p):
    a = analyse(example(name))
    assert (a["l"], a["rank_G"], a["h"]) == (12, 6, 6)
    assert (a["q"], a["e"], a["p"]) == (q, e, p)
    assert np.array(a["E"]).shape == (12, e)
    assert np.array(a["P"]).shape == (12, p)
    assert a["unresisted_object_motions"] == []
    assert a["load_balanced"]


def test_jacobian_of_the_simple_gripper():
    m = grasp_matrices(parse_spec(example("paper-4.1")))
    expected = np.zeros(12)
    expected[1] = -2 * A  # c1.fy: the finger tip moves along −y when joint 1 turns about +x
    assert np.allclose(m.J[:, 0], expected)


def test_simple_gripper_can_only_squeeze_the_object_against_the_palm():
    """4.1: the one active force pushes c1 along its normal and the palm back, equally."""
    d = decompose(grasp_matrices(parse_spec(example("paper-4.1"))))
    pattern = np.zeros(12)
    pattern[1], pattern[5], pattern[9] = 2.0, -1.0, -1.0  # c1.fy, c2.fy, c3.fy
    e = d.E[:, 0]
    assert np.allclose(np.abs(e @ pattern), np.linalg.norm(e) * np.linalg.norm(pattern))


def test_three_joint_finger_rotating_about_joint_1_changes_no_force():
    """4.3: turning the whole finger about joint 1 carries the object rigidly."""
    d = decompose(grasp_matrices(parse_spec(example("paper-4.3"))))
    m = d.matrices
    dq = np.array([1.0, 0.0, 0.0])
    # the same rotation of the object, about joint 1's axis (x through the origin),
    # as a twist about the reference point p: Δr = Δφ × (p − o)
    du = np.array([0, 0, 0, 1.0, 0, 0])
    du[:3] = np.cross(du[3:], np.array(example("paper-4.3")["reference_point"]))
    assert np.allclose(m.J @ dq, m.G.T @ du)


def test_examples_are_all_listed_and_valid():
    assert example_names() == [
        "allegro-fingertip",
        "allegro-power",
        "bad-normal",
        "mujoco-parallel-jaw-soft",
        "mujoco-three-finger-box",
        "paper-4.1",
        "paper-4.1-capped",
        "paper-4.1-preloaded",
        "paper-4.1-small-motion",
        "paper-4.2",
        "paper-4.3",
        "paper-4.4",
        "paper-4.4-small-motion",
        "parallel-jaw",
        "parallel-jaw-flipped",
    ]
    for name in example_names():
        if name == "bad-normal":  # malformed on purpose, to show an error
            with pytest.raises(SpecError, match=r"contacts\[2\]\.normal: must be a non-zero vector"):
                parse_spec(example(name))
        else:
            parse_spec(example(name))
