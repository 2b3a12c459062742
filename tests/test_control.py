"""The closed loop on the Allegro-class scenes, in MuJoCo: the scenes grasp as they are named, and
the push protocol's verdicts with and without the controller (docs/mujoco.md, pushes)."""

from __future__ import annotations

import json
import warnings

import mujoco
import numpy as np
import pytest
from graspopt.mujoco import GraspController, initial_state, settle, spec_from_mujoco
from graspopt.mujoco.allegro import FLEXION
from graspopt.mujoco.push import DIRECTIONS, opened, push, push_all
from graspopt.solver import solve

from .cli import graspopt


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


@pytest.fixture(scope="module")
def gentle(fingertip) -> list:
    """The six pushes of the fingertip grasp under the gentle controller, at 100 Hz."""
    model, data = fingertip
    return push_all(model, data, "ball", force=2.0, control="gentle", rate=100)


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


def test_without_the_controller_the_fingertip_grasp_holds_every_push(fingertip):
    """The scene's fixed squeeze (about 30 N on a 0.12 kg ball) holds 2 N pushes every way."""
    model, data = fingertip
    pushes = push_all(model, data, "ball", force=2.0, control=None)
    assert [p.direction for p in pushes] == list(DIRECTIONS)
    assert all(p.held for p in pushes), [(p.direction, p.moved, p.turned, p.speed) for p in pushes]
    assert all(np.all(np.isnan(p.margin)) for p in pushes)  # no controller, no margin


def test_the_gentle_controller_holds_the_fingertip_pushes_with_a_fraction_of_the_squeeze(fingertip, gentle):
    """p = 0: the joints reach every internal force, so the least squeeze is a small part of the
    fixed one. Measured: 6 of 6 held at 20-31 % of the fixed squeeze (25 % on average)."""
    model, data = fingertip
    fixed = sum(p.mean_squeeze for p in push_all(model, data, "ball", control=None)) / len(DIRECTIONS)
    pushes = gentle
    assert all(p.held for p in pushes), [(p.direction, p.moved, p.turned, p.speed) for p in pushes]
    ratios = [p.mean_squeeze / fixed for p in pushes]
    assert np.mean(ratios) <= 0.30 and max(ratios) <= 0.35, ratios
    assert all(p.contacts == 4 for p in pushes)
    assert all(np.nanmin(p.margin) >= 0.5 - 1e-6 for p in pushes)  # the required margin, every step


def test_under_the_downward_push_the_fingertip_squeeze_is_the_least_the_margins_allow(fingertip):
    """Along gravity the push and the weight (3.2 N) hang on the tips' friction, and a 0.5 N margin
    at each of them needs more than 30 % of the fixed squeeze: at the run's end graspopt's own
    min_force answer for that state is 10.08 N of the fixed 30.4 N (33 %), and the controller
    holds within 2 % of it. Measured at 100 Hz: 10.12 N at the end, a mean of 9.6 N over the run
    (32 %)."""
    model, data = fingertip
    made = []

    def control(m: mujoco.MjModel, d: mujoco.MjData) -> GraspController:
        made.append(GraspController(m, d, "ball", objective="gentle", rate=100))
        return made[-1]

    pushed = push(model, data, "ball", "-z", 2.0, 2.0, control, lead=2.0)
    fixed = push(model, data, "ball", "-z", 2.0, 2.0, None).mean_squeeze
    ctl = made[-1]
    mujoco.mj_forward(ctl.model, ctl.data)
    least = solve(ctl.spec_now(ctl.model, ctl.data))
    floor = sum(c["normal_force"] for c in least["contacts"])
    assert pushed.held and least["status"] == "optimal"
    assert floor > 0.30 * fixed, (floor, fixed)
    assert abs(pushed.squeeze[-1] - floor) <= 0.02 * floor, (pushed.squeeze[-1], floor)


def test_the_gentle_controller_holds_the_power_pushes_near_the_least_squeeze(power):
    """p = 8: two thirds of the squeeze stay, preload the joints cannot change while every contact
    stays and what the margins need. The least squeeze the joints reach (graspopt's own min_force answer at the start,
    preload held) is the controller's floor. Measured: 93.3 N of the fixed 137.7 N; 6 of 6 held at
    a mean of 98-99 N."""
    model, data = power
    least = solve(spec_from_mujoco(model, data, "ball", objective={"kind": "min_force", "margin": 0.5}))
    floor = sum(c["normal_force"] for c in least["contacts"])
    pushes = push_all(model, data, "ball", force=2.0, control="gentle", rate=100)
    assert all(p.held for p in pushes), [(p.direction, p.moved, p.turned, p.speed) for p in pushes]
    assert all(abs(p.mean_squeeze - floor) <= 0.15 * floor for p in pushes), (floor, [p.mean_squeeze for p in pushes])


def test_the_hand_opened_to_the_controllers_squeeze_holds_fewer_pushes(fingertip, gentle):
    """The open-loop alternative: the flexion set-points opened together by one angle until the
    grasp squeezes what the gentle controller did on average. Measured: 0.045 rad, one tip lost,
    2 of 6 pushes held (the controller: 6 of 6): the controller puts the force where the push needs
    it."""
    model, data = fingertip
    controlled = gentle
    target = float(np.mean([p.mean_squeeze for p in controlled]))
    angle, state = opened(model, data, "ball", target, FLEXION)
    assert 0 < angle < 0.5
    held = sum(p.held for p in push_all(model, state, "ball", control=None))
    assert sum(p.held for p in controlled) == 6 and held < 6, held


def test_the_cli_runs_the_push_protocol_and_plots_it(tmp_path):
    picture = tmp_path / "pushes.png"
    done = graspopt("mujoco", "graspopt:allegro-fingertip", "--control", "--objective", "none", "--plot",
                    str(picture), timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert [p["direction"] for p in out["pushes"]] == list(DIRECTIONS) and out["objective"] is None
    assert all(p["held"] for p in out["pushes"]) and all(m is None for m in out["pushes"][0]["margin"])
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = graspopt("mujoco", "graspopt:allegro-fingertip", "--control", "--objective", "none", "--format",
                     "table", timeout=600)  # fmt: skip
    assert table.stdout.rstrip().endswith("held 6 of 6 pushes"), table.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--objective", "fast"],
            "graspopt: error: --objective: gentle, hold, firm, none or a JSON objective, got 'fast'",
        ),
        (["--push", "0"], "graspopt: error: --push, --duration and --rate: must be > 0"),
    ],
)
def test_the_push_protocol_refuses_bad_options_in_one_line(args, message):
    done = graspopt("mujoco", "graspopt:allegro-fingertip", "--control", "--settle", "0", *args)
    assert done.returncode == 2 and done.stderr.strip() == message, done.stderr


def test_the_control_bench_times_the_step_beside_bare_clarabel():
    from graspopt.bench import control

    row = control.run(seconds=0.1)
    assert row["case"] == "allegro-power" and row["joints"] == 16 and row["contacts"] >= 8
    assert 0 < row["bare"] < row["solve"] and 0 < row["read"] < row["fresh"] and 0 < row["bare_update"]
    assert 0 < row["relinearised"] <= 1  # the first step reads the geometry afresh
    assert control.table(row).startswith(f"allegro-power ({row['contacts']} contacts, 16 joints), median ms: step ")
