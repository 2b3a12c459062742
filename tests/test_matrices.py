"""G, J and the tangents of the geometry form against their definitions, contact by contact.

The package builds them vectorised over contacts; here each is written from
docs/method.md's conventions one contact at a time, and the link-point
displacement is a finite difference of the point rotated (or slid) about each
joint on its path.
"""

from __future__ import annotations

import numpy as np
from graspopt.solver import grasp_matrices, parse_spec, solve
from hypothesis import given, settings
from scipy.spatial.transform import Rotation

from .strategies import grasp_specs

SIZE = {"frictionless": 1, "hard_finger": 3, "soft_finger": 4, "complete": 6}


def _selection(model: str, n: np.ndarray) -> np.ndarray:
    s = np.zeros((6, SIZE[model]))
    if model == "frictionless":
        s[:3, 0] = n
    else:
        s[:3, :3] = np.eye(3)
        if model == "soft_finger":
            s[3:, 3] = n
        if model == "complete":
            s[3:, 3:] = np.eye(3)
    return s


def _path(joints: list, link: str | None) -> list[int]:
    """Indices of the joints from the base to ``link``'s joint."""
    index = {j.name: i for i, j in enumerate(joints)}
    out = []
    while link is not None:
        out.append(index[link])
        link = joints[index[link]].parent
    return out


def _moved(joint, point: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(point after a joint motion h, rotation vector of the link) [m, rad]."""
    s = np.asarray(joint.axis)
    if joint.type == "prismatic":
        return point + h * s, np.zeros(3)
    o = np.asarray(joint.origin)
    return o + Rotation.from_rotvec(h * s).apply(point - o), h * s


@settings(max_examples=60, deadline=None)
@given(grasp_specs())
def test_geometry_form_matrices_follow_their_definitions(spec):
    s = parse_spec(spec)
    m = grasp_matrices(s)
    p = np.asarray(s.reference_point)
    h = 1e-6
    for i, c in enumerate(s.contacts):
        blk, n, pos = m.blocks[i], np.asarray(c.normal), np.asarray(c.position)
        S = _selection(c.model, n)
        r = pos - p  # rows e_i × r make [r]×, the moment arm about p
        W = np.block([[np.eye(3), np.zeros((3, 3))], [np.cross(np.eye(3), r), np.eye(3)]])
        np.testing.assert_allclose(m.G[:, blk], W @ S, atol=1e-12)
        D = np.zeros((6, len(s.joints)))
        for k in _path(s.joints, c.link):  # central differences of the point and the link's rotation
            plus, rot_plus = _moved(s.joints[k], pos, h)
            minus, rot_minus = _moved(s.joints[k], pos, -h)
            D[:, k] = np.concatenate([(plus - minus), (rot_plus - rot_minus)]) / (2 * h)
        np.testing.assert_allclose(m.J[blk], S.T @ D, atol=1e-8)
        # the tangents: with n a right-handed orthonormal frame, o1 ⟂ the axis least aligned with n
        o1, o2 = m.tangents[i]
        frame = np.array([o1, o2, n])
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) > 0
        assert abs(o1[int(np.argmin(np.abs(n)))]) < 1e-12


def test_a_normal_through_the_reference_point_has_no_moment_arm():
    """(c − p) × n cancels exactly: G's moment rows are 0, not BLAS round-off (~1e-19), which would
    set the length scale and blow the load's share up to 1e17 N (a hypothesis case found it)."""
    contact = {
        "link": None,
        "position": [-0.05, -0.05, -0.05],
        "normal": [-1.0, -1.0, -1.0],
        "model": "frictionless",
        "compliance": {"linear": 1e-05, "angular": 0.05},
    }
    spec = {
        "reference_point": [-0.02, -0.02, -0.02],
        "joints": [{"name": "j0", "axis": [-1.0, -1.0, -1.0], "origin": [-0.1, -0.1, -0.1], "stiffness": 1.0}],
        "contacts": [contact | {"name": "c0"}, contact | {"name": "c1"}],
        "load": {"moment": [0.0, -1.0, 0.0]},
    }
    m = grasp_matrices(parse_spec(spec))
    assert not m.G[3:].any() and m.length_scale == 1.0
    r = solve(spec)
    assert r["status"] == "unbalanced" and "moment about y, -1 N·m" in r["message"]
