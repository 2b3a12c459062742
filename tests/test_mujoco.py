"""The MuJoCo bridge against MuJoCo itself: its J against finite differences of MuJoCo's
kinematics, its G against the wrench map of the contacts' positions, its normal stiffness against a
push in the simulation, and graspopt's answers against what the shipped scenes then do in physics
(docs/mujoco.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from graspopt.mujoco import SCENES, check, initial_state, settle, spec_from_mujoco
from graspopt.mujoco.bridge import read
from graspopt.solver import SpecError, grasp_matrices, solve
from graspopt.solver.model.errors import SceneError
from graspopt.solver.model.examples import example

from .cli import graspopt

ROOT = Path(__file__).resolve().parent.parent
SIZE = {"frictionless": 1, "hard_finger": 3, "soft_finger": 4, "complete": 6}


@pytest.fixture(scope="module", params=sorted(name for name, body in SCENES.items() if body == "box"))
def scene(request):
    """A shipped box scene settled from its grasp keyframe: (name, model, data)."""
    model, data = initial_state(f"graspopt:{request.param}")
    settle(model, data, "box")
    return request.param, model, data


def _material_point(model, data, body: int, point: np.ndarray, qpos: np.ndarray):
    """Where the point fixed in ``body`` at the state is, and the body's orientation, at ``qpos``."""
    local = data.xmat[body].reshape(3, 3).T @ (point - data.xpos[body])
    probe = mujoco.MjData(model)
    probe.qpos[:] = qpos
    mujoco.mj_kinematics(model, probe)
    return probe.xpos[body] + probe.xmat[body].reshape(3, 3) @ local, probe.xmat[body].reshape(3, 3).copy()


def test_J_is_the_finite_difference_of_mujocos_kinematics_at_the_contact_points(scene):
    _, model, data = scene
    spec = spec_from_mujoco(model, data, "box")
    grasp = read(model, data, "box")
    J = np.asarray(spec.matrices.J)
    h, start = 1e-6, 0
    for touch, contact in zip(grasp.contacts, spec.contacts, strict=True):
        point, n = data.contact[touch.index].pos.copy(), np.asarray(contact.normal)
        block = np.zeros((SIZE[contact.model], len(grasp.joints)))
        for k, joint in enumerate(grasp.joints):
            plus, minus = data.qpos.copy(), data.qpos.copy()
            plus[joint.qpos] += h
            minus[joint.qpos] -= h
            (p1, r1), (p0, r0) = (_material_point(model, data, touch.body, point, q) for q in (plus, minus))
            turn = r1 @ r0.T  # the body's rotation over 2h, a small one: its axial vector
            omega = 0.5 * np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]])
            linear, angular = (p1 - p0) / (2 * h), omega / (2 * h)
            block[:, k] = {"frictionless": [n @ linear], "hard_finger": linear,
                           "soft_finger": [*linear, n @ angular], "complete": [*linear, *angular]}[contact.model]  # fmt: skip
        got = J[start : start + len(block)]
        np.testing.assert_allclose(got, block, rtol=0, atol=1e-6 * np.abs(block).max())
        start += len(block)


def test_G_is_the_wrench_map_of_the_contacts_positions(scene):
    _, model, data = scene
    spec = spec_from_mujoco(model, data, "box")
    p = np.asarray(spec.reference_point)
    np.testing.assert_allclose(p, data.subtree_com[model.body("box").id])
    columns = []
    for c in spec.contacts:
        arm, n = np.asarray(c.position) - p, np.asarray(c.normal)
        for e in np.eye(3):  # a force along e at the contact: (e, arm × e)
            columns.append([*e, *np.cross(arm, e)])
        if c.model == "soft_finger":
            columns.append([0, 0, 0, *n])
    np.testing.assert_allclose(np.asarray(spec.matrices.G), np.array(columns).T, atol=1e-15)


def test_normal_stiffness_is_what_a_push_in_the_simulation_measures(scene):
    """Push the settled object toward -x (0.1 N, settled again): each contact's penetration changes by
    6-8 µm (the box itself moves 50-130 µm on the servos), and its normal force by its stiffness
    times that change."""
    _, model, data = scene
    spec = spec_from_mujoco(model, data, "box")
    grasp = read(model, data, "box")
    pushed = mujoco.MjData(model)
    mujoco.mj_copyData(pushed, model, data)
    pushed.xfrc_applied[grasp.root, 0] = -0.1
    settle(model, pushed, "box", shortest=1.0)
    after = {t.name: t for t in read(model, pushed, "box").contacts}
    force = np.zeros(6)
    for touch, contact in zip(grasp.contacts, spec.contacts, strict=True):
        mujoco.mj_contactForce(model, data, touch.index, force)
        f0, d0 = force[0], data.contact[touch.index].dist
        moved = after[touch.name].index
        mujoco.mj_contactForce(model, pushed, moved, force)
        f1, d1 = force[0], pushed.contact[moved].dist
        assert abs(d1 - d0) > 2e-6  # the push moved this contact
        measured = -(f1 - f0) / (d1 - d0)
        assert measured == pytest.approx(1.0 / contact.compliance.normal, rel=0.05)


def test_the_current_forces_balance_the_load_as_measured(scene):
    """The forces mj_contactForce gives, turned into the spec's frame, balance the object's weight."""
    _, model, data = scene
    spec = spec_from_mujoco(model, data, "box")
    G, w = np.asarray(spec.matrices.G), spec.wrench()
    assert w[2] == pytest.approx(-0.1 * 9.81)
    np.testing.assert_allclose(G @ np.asarray(spec.current_forces), -w, atol=2e-3)


#: Extra loads on the object, each side of where its grasp stops holding [N, N·m].
LOADS = {
    "three-finger-box": [{"force": [0, 0, -1.0]}, {"force": [0.3, 0, 0]}, {"force": [0, 0, -1.8]},
                         {"force": [0, 0, -2.5]}, {"force": [0, 0, -3.0]}, {"moment": [0, 0, 0.02]}],
    "parallel-jaw-soft": [{"force": [1.0, 0, 0]}, {"force": [0, 0, -5.0]}, {"moment": [0.02, 0, 0]},
                          {"force": [0, 0, -8.0]}, {"moment": [0.06, 0, 0]}],
}  # fmt: skip
#: Headroom below the servos' force range (a servo at its limit is no longer a spring).
LIMITS = {"three-finger-box": {"joint_torque": 0.25}, "parallel-jaw-soft": {"joint_torque": 5.0}}


@pytest.fixture(scope="module")
def trials(scene):
    name, model, data = scene
    out = []
    for load in LOADS[name]:
        spec = spec_from_mujoco(model, data, "box", load=load, limits=LIMITS[name])
        result = solve(spec)
        out.append((load, spec, result, check(model, data, result, "box", load=load)))
    return out


def test_the_verdict_is_the_simulations_clear_of_the_boundary(trials):
    verdicts = set()
    for load, _, result, sim in trials:
        largest = max(c["normal_force"] for c in result["contacts"])
        if abs(result["margin"]) > 0.05 * largest:
            assert result["holds"] == sim["held"], (load, result["margin"], sim["max_slip"])
            verdicts.add(sim["held"])
    assert verdicts == {True, False}  # both sides of the boundary were tried


def test_held_grasps_have_the_predicted_forces(trials):
    for load, _, result, sim in trials:
        if result["holds"] and sim["held"]:
            assert sim["force_error_relative"] < 0.06, load


def test_the_measured_forces_balance_the_load_in_the_specs_frame(trials):
    """After the check, the forces the simulation measures, read into the spec's components (the
    soft fingers' torsion too), balance the load: the bridge's frames and signs are MuJoCo's. G is
    the start's, so the moment's balance is held to what the object's motion moved the arms by
    (a torsion of the wrong sign would leave 0.02 N·m on the jaw's twisting load)."""
    for load, spec, _, sim in trials:
        if sim["held"]:
            measured = np.array([x for c in sim["contacts"] for x in c["t_measured"]])
            residual = np.asarray(spec.matrices.G) @ measured + spec.wrench()
            moved = np.asarray(sim["object_displacement"]["measured"])
            arms = np.linalg.norm(moved[:3]) + 0.05 * np.linalg.norm(moved[3:])  # the box's half-diagonal
            forces = sum(np.linalg.norm(c["t_measured"][:3]) for c in sim["contacts"])
            assert np.abs(residual[:3]).max() < 2e-3, (load, residual)
            assert np.abs(residual[3:]).max() < 2e-4 + forces * arms, (load, residual)


def test_the_object_moves_as_predicted(trials):
    """The object's whole displacement against the measured one, translation and rotation apart,
    within 20 % of the motions the model adds up (its load part and its set-points' part: a total
    where the two cancel is not a scale), wherever either moves the object beyond the noise of a
    simulation whose friction is rigid (1 µm, 0.1 mrad)."""
    compared = 0
    for load, _, result, sim in trials:
        if not (result["holds"] and sim["held"]):
            continue
        measured, predicted = (
            np.asarray(sim["object_displacement"]["measured"]),
            np.asarray(result["object_displacement"]),
        )
        parts = [np.asarray(p) for p in result["object_displacement_parts"].values()]
        for part, noise in ((slice(0, 3), 1e-6), (slice(3, 6), 1e-4)):
            if max(np.linalg.norm(measured[part]), np.linalg.norm(predicted[part])) > noise:
                scale = sum(np.linalg.norm(p[part]) for p in parts)
                assert np.linalg.norm(predicted[part] - measured[part]) < 0.2 * scale, (load, measured, predicted)
                compared += 1
    assert compared >= 1


def test_a_scene_without_noslip_is_warned_about_creep():
    model, data = initial_state("graspopt:three-finger-box")
    settle(model, data, "box")
    model.opt.noslip_iterations = 0
    result = solve(spec_from_mujoco(model, data, "box", limits=LIMITS["three-finger-box"]))
    sim = check(model, data, result, "box")
    assert "noslip_iterations is 0" in sim["warnings"][0]


def test_what_the_bridge_cannot_read_is_refused_by_name():
    model, data = initial_state("graspopt:three-finger-box")
    settle(model, data, "box")
    with pytest.raises(SceneError, match=r"object: no body 'bo' in the scene; bodies: box, f1_base"):
        spec_from_mujoco(model, data, "bo")
    with pytest.raises(SpecError, match=r"load: .*6 numbers"):
        spec_from_mujoco(model, data, "box", load=[1, 2])
    ball = mujoco.MjModel.from_xml_string(
        '<mujoco><option cone="elliptic"/><worldbody><body name="box"><freejoint/><geom size=".1"/></body>'
        '<body name="arm"><joint name="shoulder" type="ball"/><geom size=".1" pos=".3 0 0"/></body>'
        "</worldbody></mujoco>"
    )
    with pytest.raises(SceneError, match=r"joint 'shoulder': a ball joint: the bridge takes hinge and slide"):
        spec_from_mujoco(ball, mujoco.MjData(ball), "box")
    unservoed = mujoco.MjModel.from_xml_string(
        '<mujoco><option cone="elliptic"/><worldbody><body name="box"><freejoint/><geom size=".1"/></body>'
        '<body name="arm"><joint name="elbow"/><geom size=".1" pos=".3 0 0"/></body></worldbody></mujoco>'
    )
    with pytest.raises(SceneError, match=r"joint 'elbow': has no position servo"):
        spec_from_mujoco(unservoed, mujoco.MjData(unservoed), "box")


def test_the_cli_reads_solves_and_checks_a_shipped_scene():
    done = graspopt("mujoco", "graspopt:parallel-jaw-soft", "--load", '{"force": [1, 0, 0]}', "--check",
                "--spec", json.dumps({"limits": LIMITS["parallel-jaw-soft"]}))  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["holds"] and out["simulation"]["held"]
    assert out["scene"]["object"] == "box" and [c["name"] for c in out["contacts"]] == ["left_pad/box", "right_pad/box"]
    table = graspopt("mujoco", "graspopt:three-finger-box", "--check", "--format", "table")
    assert table.returncode == 0 and "simulation: held" in table.stdout, table.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["graspopt:nope"], "graspopt: error: scene: no shipped scene 'nope'; shipped: three-finger-box"),
        (["graspopt:three-finger-box", "--object", "cup"], "graspopt: error: object: no body 'cup'"),
        (["graspopt:three-finger-box", "--load", "{"], "graspopt: error: --load"),
        (["graspopt:three-finger-box", "--spec", "[1]"], "graspopt: error: --spec: give a JSON object"),
        (["missing.xml", "--object", "box"], "graspopt: error: scene: no file 'missing.xml'"),
        (["graspopt:three-finger-box", "--settle", "-1"], "graspopt: error: --settle: must be ≥ 0 seconds"),
    ],
)
def test_the_cli_refuses_bad_input_in_one_line(args, message):
    done = graspopt("mujoco", *args)
    assert done.returncode == 2 and done.stderr.startswith(message) and len(done.stderr.splitlines()) == 1, done.stderr


def test_the_cli_names_where_an_mjcf_is_wrong(tmp_path):
    (tmp_path / "bad.xml").write_text('<mujoco><worldbody><geom size="a"/></worldbody></mujoco>')
    done = graspopt("mujoco", str(tmp_path / "bad.xml"), "--object", "box")
    message = "graspopt: error: scene: bad.xml: XML Error: bad format in attribute 'size'; Element 'geom', line 1"
    assert done.returncode == 2 and done.stderr.startswith(message) and len(done.stderr.splitlines()) == 1, done.stderr


def test_the_shipped_examples_are_what_the_scenes_give_now(scene):
    """solver/data/mujoco-*.json (the viewer's links to the scenes) are the settled scenes read
    today: examples/make_mujoco_specs.py writes them again when a scene or the bridge changes."""
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from make_mujoco_specs import example_of
    finally:
        sys.path.pop(0)
    name = scene[0]
    assert _close(example(f"mujoco-{name}"), example_of(name))


def _close(a, b) -> bool:
    """Equal structure, numbers to 1e-9 relative (a scene settles to the machine's last bits)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float | int) and not isinstance(a, bool):
        return abs(a - b) <= 1e-9 * max(1.0, abs(a))
    return a == b


def test_the_matrices_of_the_spec_are_graspopts(scene):
    """The bridge's spec goes through graspopt's own parsing: K from the split compliances."""
    _, model, data = scene
    m = grasp_matrices(spec_from_mujoco(model, data, "box"))
    assert np.all(np.linalg.eigvalsh(m.K) > 0)


#: A finger whose servo closes on its set-point through heavy damping, beside a box resting on
#: nothing that moves: after a second the finger still turns, at 2.6e-5 rad/s (damping 2e4) or
#: 0.024 rad/s (damping 20); its tip, 0.06 m from the hinge, at 1.5e-6 or 1.5e-3 m/s.
_SLOW_FINGER = """<mujoco>
  <worldbody>
    <body name="box" pos="0.2 0 0.1"><geom type="box" size="0.02 0.02 0.02"/></body>
    <body name="finger" pos="0 0 0.1">
      <joint name="index_flex" type="hinge" axis="0 1 0" damping="{damping}"/>
      <geom type="capsule" fromto="0 0 0 0.05 0 0" size="0.01" mass="0.05"/>
    </body>
  </worldbody>
  <actuator><position name="servo" joint="index_flex" kp="1"/></actuator>
  <keyframe><key name="grasp" qpos="0" ctrl="0.5"/></keyframe>
</mujoco>"""


def test_a_creeping_scene_is_read_with_a_warning_naming_its_fastest_joint(tmp_path):
    import warnings

    from graspopt.mujoco import CreepWarning

    creeping = tmp_path / "creep.xml"
    creeping.write_text(_SLOW_FINGER.format(damping=20000))
    model, data = initial_state(str(creeping))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert settle(model, data, "box", longest=1.0) == pytest.approx(1.0)
    (w,) = [w for w in caught if issubclass(w.category, CreepWarning)]
    assert str(w.message) == (
        "the scene still creeps: after 1 s of settling the fastest is joint index_flex, moving a point at "
        "1.5e-06 m/s (below 0.0001 m/s); read as it is"
    )
    moving = tmp_path / "moving.xml"
    moving.write_text(_SLOW_FINGER.format(damping=20))
    model, data = initial_state(str(moving))
    with pytest.raises(SceneError) as info:  # the finger moves, not the box: the message says so
        settle(model, data, "box", longest=1.0)
    assert str(info.value) == (
        "scene: the scene still moves: after 1 s of settling the fastest is joint index_flex, moving a point at "
        "0.0015 m/s: do the servos hold it?"
    )
    done = graspopt("mujoco", str(creeping), "--object", "box", "--settle", "1", "--spec-only")
    assert "graspopt: warning: the scene still creeps: after 1 s of settling the fastest is joint index_flex" in (
        done.stderr
    )


def test_the_bridges_default_answer_stays_inside_the_linear_model():
    """Without the servos' torque bounds (a user's 1000 N·m) and a 200 N force cap, the answer to
    the box turns a finger 0.39 rad and the box 0.42 rad: outside the model. The CLI bounds the
    displacements by the model's thresholds unless the user bounds them, and says so."""
    loose = {"limits": {"joint_torque": 1000, "normal_force": [0, 200]}}
    model, data = initial_state("graspopt:three-finger-box")
    free = solve(spec_from_mujoco(model, data, "box", **loose))
    assert free["validity"]["linear_model_ok"] is False
    done = graspopt("mujoco", "graspopt:three-finger-box", "--settle", "0", "--spec", json.dumps(loose))
    out = json.loads(done.stdout)
    assert out["validity"]["linear_model_ok"] is True and out["holds"]
    assert set(out["scene"]["bounds"]["joint_displacement"].values()) == {0.1}
    assert out["scene"]["bounds"]["object_displacement"]["rotation"] == 0.1
    own = loose | {"limits": loose["limits"] | {"joint_displacement": 0.5}}
    done = graspopt("mujoco", "graspopt:three-finger-box", "--settle", "0", "--spec", json.dumps(own))
    assert json.loads(done.stdout)["scene"]["bounds"] is None  # the user's own bounds are kept


@pytest.mark.parametrize("bound", [10.0, 0.0954])
def test_a_bounded_soft_jaw_is_solved_not_called_unbounded(bound):
    """The soft jaw under torque and displacement bounds: the compiled program, stated where the
    bounds are boxes, was declared unbounded by Clarabel's equilibrated solve after one iteration.
    Its optimum is the one-off and cvxpy's (margin 2.7095 N, both jaws at their torque bounds)."""
    model, data = initial_state("graspopt:parallel-jaw-soft")
    settle(model, data, "box")
    limits = {"joint_torque": 5.0, "joint_displacement": bound}
    spec = spec_from_mujoco(model, data, "box", load={"force": [1, 0, 0]}, limits=limits)
    compiled, oracle = solve(spec), solve(spec.model_copy(update={"solver": "cvxpy"}))
    assert compiled["status"] == oracle["status"] == "optimal"
    assert compiled["margin"] == pytest.approx(oracle["margin"], rel=1e-6)
    assert compiled["joint_torques"] == pytest.approx([4.0, 5.0], rel=1e-6)


@pytest.fixture(scope="module")
def settled_box() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model, data = initial_state("graspopt:three-finger-box")
    settle(model, data, "box")
    return model, data


@pytest.fixture
def box(settled_box) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The settled three-finger box, a state of the test's own to control."""
    model, start = settled_box
    data = mujoco.MjData(model)
    mujoco.mj_copyData(data, model, start)
    return model, data


def _run(ctl, model, data, seconds: float) -> None:
    for _ in range(round(seconds / model.opt.timestep)):
        ctl(model, data)
        mujoco.mj_step(model, data)


def test_the_gentle_controller_keeps_its_margin_and_records_each_step(box):
    """Closed loop on the box: each control step reads the measured forces, solves the least squeeze
    with a 0.5 N margin (then, at the start's least squeeze, the least change), and moves the
    set-points within the trust region; the box stays put."""
    from graspopt.mujoco.control import GraspController

    model, data = box
    ctl = GraspController(model, data, "box", rate=100)
    _run(ctl, model, data, 1.0)
    steps = round(1.0 / model.opt.timestep)
    assert len(ctl.step_times) == steps and len(ctl.record) == steps // round(0.01 / model.opt.timestep)  # 100 Hz
    last = ctl.record[-1]
    assert {s.status for s in ctl.record} == {"optimal"}
    assert all(s.margin >= 0.5 - 1e-6 for s in ctl.record)  # min_force, then min_change: the margin kept
    # down to the least squeeze of the start's grasp, then held there (measured, not predicted)
    assert ctl._floor is not None and 0.85 * ctl._floor <= last.squeeze <= 1.15 * ctl._floor, (ctl._floor, last)
    assert last.contacts == ("f1_tip/box", "f2_tip/box", "f3_tip/box")
    assert max(abs(v) for v in last.displacement[:3]) < 1e-3 and max(abs(v) for v in last.displacement[3:]) < 0.01
    assert all(max(map(abs, s.command)) <= 0.01 + 1e-12 for s in ctl.record)  # the trust region, rad
    firm = GraspController(model, mujoco.MjData(model), "box", objective="firm")
    assert firm._objective == {"kind": "max_margin"}


def test_a_step_solves_its_last_linearisation_until_the_grasp_drifts(box):
    """The geometry is read afresh at the first step, and again only once the grasp has moved
    beyond the tolerance; in between a step solves the last one with the forces measured now. Read
    at every step instead, the box ends within 5 % of the same squeeze and 0.1 mm of the same place."""
    from graspopt.mujoco.control import GraspController

    model, data = box
    every = mujoco.MjData(model)
    mujoco.mj_copyData(every, model, data)
    ctl = GraspController(model, data, "box", rate=100)
    always = GraspController(model, every, "box", rate=100, relinearise=(0.0, 0.0))
    _run(ctl, model, data, 1.0)
    _run(always, model, every, 1.0)
    fresh = [s.relinearised for s in ctl.record]
    assert fresh[0] and 0 < sum(fresh) < len(fresh), fresh
    assert all(always_step.relinearised for always_step in always.record[1:] if always_step.command != (0.0,) * 9)
    mine, theirs = ctl.record[-1], always.record[-1]
    assert mine.squeeze == pytest.approx(theirs.squeeze, rel=0.05), (mine, theirs)
    assert np.linalg.norm(np.subtract(mine.displacement[:3], theirs.displacement[:3])) < 1e-4


def test_a_linearisation_drifts_by_its_contacts_normals_points_and_joints(box):
    """Each of the four tests that end a linearisation, alone, against one that stays."""
    import dataclasses

    from graspopt.mujoco.bridge import measure, subtree
    from graspopt.mujoco.control import GraspController, Linearisation

    model, data = box
    mujoco.mj_forward(model, data)
    root = model.body("box").id
    bodies = subtree(model, root)
    now = measure(model, data, bodies, set(range(1, model.nbody)) - bodies)
    ctl = GraspController(model, data, "box")
    q = np.zeros(len(ctl._joints))
    linear = Linearisation(ctl.spec_now(model, data), now, q)
    tolerance = (0.01, 0.001, np.full(len(q), 0.01))

    def turned(normals, angle):  # each normal turned by ``angle`` about a direction across it
        axis = np.cross(normals, [0.0, 0.0, 1.0] if abs(normals[0, 2]) < 0.9 else [1.0, 0.0, 0.0])
        axis /= np.linalg.norm(axis, axis=1)[:, None]
        return normals * np.cos(angle) + np.cross(axis, normals) * np.sin(angle)

    assert not linear.drifted(now, q, tolerance)
    assert not linear.drifted(dataclasses.replace(now, positions=now.positions + 0.0009 / np.sqrt(3)), q, tolerance)
    assert linear.drifted(dataclasses.replace(now, positions=now.positions + 0.0011 / np.sqrt(3)), q, tolerance)
    assert not linear.drifted(dataclasses.replace(now, normals=turned(now.normals, 0.009)), q, tolerance)
    assert linear.drifted(dataclasses.replace(now, normals=turned(now.normals, 0.011)), q, tolerance)
    assert linear.drifted(now, q + np.eye(len(q))[4] * 0.011, tolerance)
    assert linear.drifted(dataclasses.replace(now, contacts=now.contacts[:2]), q, tolerance)
    # by default the tolerance is the trust region's, whatever it is
    wider = GraspController(model, data, "box", trust=(0.02, 0.002))
    assert wider._drift[:2] == (0.02, 0.002) and np.all(wider._drift[2] == 0.02)  # its joints are hinges


def test_an_infeasible_step_still_moves_the_hand(box):
    """Limits no grasp meets (every normal force at most 0.1 N): each step is infeasible, and the
    hand moves toward the widened problem's best answer instead of freezing."""
    from graspopt.mujoco.control import GraspController

    model, data = box
    before = data.ctrl.copy()
    ctl = GraspController(model, data, "box", limits={"normal_force": [0, 0.1]}, rate=100)
    _run(ctl, model, data, 0.1)
    # the widened answer opens the hand until the box falls out of it: then there is no contact
    statuses = [s.status for s in ctl.record]
    assert statuses[0] == "infeasible" and set(statuses) <= {"infeasible", "no_contact"}, statuses
    assert all(max(map(abs, s.command)) > 0 for s in ctl.record if s.status == "infeasible")
    assert not np.allclose(data.ctrl, before)


def test_a_lost_contact_is_a_step_like_any_other(box):
    """A finger opened away from the box mid-run: the next steps read the two contacts left and go
    on; with no contact at all the hand holds still and the step says so."""
    from graspopt.mujoco.control import GraspController

    model, data = box
    ctl = GraspController(model, data, "box", objective="firm", rate=100)
    _run(ctl, model, data, 0.1)
    opened = [j for j in ctl._joints if j.name == "f1_pitch1"][0]
    for a, gear in zip(opened.actuators, opened.gears, strict=True):
        data.ctrl[a] -= gear * 1.0  # open the first finger by a radian
    _run(ctl, model, data, 0.5)
    counts = [len(s.contacts) for s in ctl.record]
    assert counts[0] == 3 and min(counts) < 3, counts
    assert all(s.status in ("optimal", "infeasible", "unbalanced", "no_contact") for s in ctl.record)


def test_a_step_whose_program_fails_holds_the_hand_still(box, monkeypatch):
    """A numerical failure is not something a test scene makes on purpose: the solve is made to
    fail (the one stand-in of these tests), and the loop goes on with the hand held still."""
    from graspopt.mujoco import control
    from graspopt.solver.model.errors import SolverError

    model, data = box
    before = data.ctrl.copy()

    def failing(handle, load, current_forces):
        raise SolverError("numerical failure", field="spec")

    monkeypatch.setattr(control.CompiledHandle, "solve_arrays", failing)
    ctl = control.GraspController(model, data, "box", rate=100)
    _run(ctl, model, data, 0.05)
    assert {s.status for s in ctl.record} == {"solver_error"} and np.array_equal(data.ctrl, before)


@pytest.mark.parametrize(
    ("objective", "limits", "field"),
    [
        ({"kind": "fastest"}, {}, "objective.kind"),
        ({"kind": "min_force"}, {}, "objective.margin"),
        ({"kind": "min_force", "margin": 0.5}, {"normal_force": [1, 0, 2]}, "limits.normal_force"),
    ],
)
def test_a_controller_refuses_an_objective_or_limits_no_step_could_use(box, objective, limits, field):
    """At construction, naming the field: read at every step instead, they failed each step alike,
    and the record said only that no step solved."""
    from graspopt.mujoco.control import GraspController

    model, data = box
    with pytest.raises(SpecError) as info:
        GraspController(model, data, "box", objective=objective, limits=limits)
    assert info.value.errors[0][0] == field, info.value.errors


def test_a_controller_refuses_pyramidal_cones_at_construction(box):
    """Each step's read of the geometry refuses them; before, a step took that refusal for a
    contact it could not read and recorded ``no_contact`` at every step."""
    from graspopt.mujoco.control import GraspController

    model, data = box
    pyramidal = mujoco.MjModel.from_xml_string(
        '<mujoco><option cone="pyramidal"/><worldbody><body name="box"><freejoint/><geom size=".1"/></body>'
        "</worldbody></mujoco>"
    )
    with pytest.raises(SceneError, match=r"option.cone: the bridge reads elliptic cones"):
        GraspController(pyramidal, mujoco.MjData(pyramidal), "box")
    GraspController(model, data, "box")  # the box scene's are elliptic
