"""Contact forces in the contacts' own frames (frame="contact"), against the world-frame forces they
rotate: the same force, its normal part the contact's normal_force, its tangents the frame's."""

from __future__ import annotations

import numpy as np
import pytest
from fastapi.testclient import TestClient
from graspopt import solver
from graspopt.service.app import app
from graspopt.solver.model.examples import example
from graspopt.solver.model.result import SolveResult
from hypothesis import given, settings

from tests.strategies import solve_specs


@settings(max_examples=60, deadline=None)
@given(solve_specs())
def test_a_contacts_frame_forces_are_its_world_forces_rotated(spec):
    world = solver.solve(spec)
    r = solver.solve(spec, frame="contact")  # the same (warm) solve, read in both frames
    scale = max(1.0, float(np.abs(r["t"] or [0.0]).max(initial=0.0)))
    for c, w in zip(r["contacts"], world["contacts"], strict=True):
        frame = c.pop("contact_frame")
        assert c.keys() == w.keys()
        axes = np.asarray(frame["axes"])
        np.testing.assert_allclose(axes @ axes.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(axes) > 0  # (n, o1, o2) right-handed
        force, moment = np.asarray(frame["force"]), np.asarray(frame["moment"])
        assert force[0] == c["normal_force"] and moment[0] == c["normal_moment"]
        np.testing.assert_allclose(axes.T @ force, c["force"], atol=1e-6 * scale)
        np.testing.assert_allclose(axes.T @ moment, c["moment"], atol=1e-6 * scale)
        assert np.linalg.norm(force[1:]) == pytest.approx(c["tangential_force"], abs=1e-6 * scale)


def test_frame_is_an_option_of_every_surface():
    spec = example("paper-4.4")
    with TestClient(app) as client:
        body = client.post("/v1/solve?frame=contact", json=spec).json()
        SolveResult.model_validate(body)
        assert all("contact_frame" in c for c in body["contacts"])
        assert "contact_frame" not in client.post("/v1/solve", json=spec).json()["contacts"][0]
        batch = client.post("/v1/solve/batch?frame=contact", json={"specs": [spec]}).json()
        assert "contact_frame" in batch["results"][0]["contacts"][0]
        bad = client.post("/v1/solve?frame=local", json=spec)
        assert bad.status_code == 422 and bad.json()["errors"][0]["field"] == "query.frame"
    with pytest.raises(ValueError, match="frame must be one of world, contact, got 'local'"):
        solver.solve(spec, frame="local")
