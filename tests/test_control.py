"""The Allegro-class scenes in MuJoCo: they grasp as they are named (docs/mujoco.md)."""

from __future__ import annotations

import warnings

import mujoco
import pytest
from graspopt.mujoco import initial_state, settle, spec_from_mujoco
from graspopt.solver import solve


def _settled(name: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model, data = initial_state(f"graspopt:{name}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the grasps creep at 1-3e-5 m/s: the warning is the bridge's test
        settle(model, data, "ball")
    return model, data


@pytest.fixture(scope="module")
def fingertip() -> tuple[mujoco.MjModel, mujoco.MjData]:
    return _settled("allegro-fingertip")


@pytest.fixture(scope="module")
def power() -> tuple[mujoco.MjModel, mujoco.MjData]:
    return _settled("allegro-power")


TIPS = ["link_3.0_tip/ball", "link_7.0_tip/ball", "link_11.0_tip/ball", "link_15.0_tip/ball"]


def test_the_power_grasp_touches_palm_inner_links_tips_and_the_thumbs_base(power):
    model, data = power
    spec = spec_from_mujoco(model, data, "ball")
    names = [c.name for c in spec.contacts]
    assert {"palm_link/ball", "link_12.0/ball", *TIPS} <= set(names), names
    assert {"link_3.0/ball", "link_7.0/ball", "link_11.0/ball"} & set(names), names  # distal links' pads
    assert solve(spec)["analysis"]["p"] > 0  # the palm cannot move: preload the joints cannot change


def test_the_fingertip_grasp_is_the_four_tips_every_internal_force_active(fingertip):
    model, data = fingertip
    spec = spec_from_mujoco(model, data, "ball")
    assert [c.name for c in spec.contacts] == TIPS
    assert solve(spec)["analysis"]["p"] == 0
