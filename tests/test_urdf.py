"""The URDF form: kinematics by pinocchio, checked against finite differences and the geometry form."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

pin = pytest.importorskip("pinocchio")

from graspopt import solver  # noqa: E402
from graspopt.solver import SpecError, parse_spec  # noqa: E402
from graspopt.solver.kinematics.matrices import grasp_matrices  # noqa: E402
from graspopt.solver.kinematics.urdf import link_point_jacobians  # noqa: E402
from graspopt.solver.model.examples import example  # noqa: E402

from tests.reference_matrices import selection  # noqa: E402
from tests.strategies import edited  # noqa: E402
from tests.urdfs import chain, on_robot  # noqa: E402

A = 0.01


def _joint(name: str, parent: str, child: str, xyz: tuple[float, float, float], kind: str = "revolute") -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}"/><axis xyz="1 0 0"/>'
        '<limit lower="-3" upper="3" effort="10" velocity="1"/></joint>'
    )


PAPER_44 = (
    '<robot name="paper44"><link name="palm"/><link name="l1"/><link name="l2"/><link name="l3"/>'
    + _joint("j1", "palm", "l1", (0, 0, 3 * A))
    + _joint("j2", "l1", "l2", (0, 3 * A, 0))
    + _joint("j3", "l2", "l3", (0, 0, -3 * A))
    + "</robot>"
)


def paper_44_as_urdf() -> dict:
    """The paper's 4.4, joints written as a URDF (same axes, same origins)."""
    geo = example("paper-4.4")
    spec = {k: v for k, v in geo.items() if k != "joints"}
    spec["robot"] = {"urdf": PAPER_44, "joint_stiffness": geo["joints"][0]["stiffness"]}
    spec["contacts"] = [c | {"link": {None: None, "j1": "l1", "j3": "l3"}[c["link"]]} for c in geo["contacts"]]
    return spec


def test_urdf_form_equals_the_geometry_form():
    geo, urdf = solver.solve(example("paper-4.4"), bases=True), solver.solve(paper_44_as_urdf(), bases=True)
    for key in ("l", "q", "rank_G", "h", "e", "p"):
        assert geo["analysis"][key] == urdf["analysis"][key]
    assert np.allclose(geo["analysis"]["E"], urdf["analysis"]["E"], atol=1e-9)
    assert np.allclose(geo["analysis"]["P"], urdf["analysis"]["P"], atol=1e-9)
    assert urdf["margin"] == pytest.approx(geo["margin"], abs=1e-7)
    assert np.allclose(geo["t"], urdf["t"], atol=1e-6)
    assert urdf["analysis"]["joint_names"] == ["j1", "j2", "j3"]


def _material_points_after(spec, model, q0: np.ndarray, k: int, eps: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """World position and rotation of each contact's link point after moving velocity index k by eps."""
    data = model.createData()
    dq = np.zeros(model.nv)
    dq[k] = eps
    pin.framesForwardKinematics(model, data, q0)
    before = {c.link: data.oMf[model.getFrameId(c.link)].copy() for c in spec.contacts if c.link}
    pin.framesForwardKinematics(model, data, pin.integrate(model, q0, dq))
    out = []
    for c in spec.contacts:
        if c.link is None:
            out.append((np.asarray(c.position), np.eye(3)))
            continue
        f0, f1 = before[c.link], data.oMf[model.getFrameId(c.link)]
        local = f0.actInv(np.asarray(c.position))
        out.append((f1.act(local), f1.rotation @ f0.rotation.T))
    return out


@pytest.mark.parametrize("name", ["allegro-power", "allegro-fingertip"])
def test_jacobian_equals_finite_differences_of_forward_kinematics(name):
    spec = parse_spec(example(name))
    kin = spec._kinematics
    D = link_point_jacobians(spec, kin)
    eps = 1e-6
    for col, v in enumerate(kin.columns):
        moved = _material_points_after(spec, kin.model, kin.q, int(v), eps)
        for i, c in enumerate(spec.contacts):
            p1, R = moved[i]
            lin = (p1 - np.asarray(c.position)) / eps
            ang = pin.log3(R) / eps
            assert np.allclose(D[i][:3, col], lin, atol=1e-5), (c.name, kin.joint_names[col])
            assert np.allclose(D[i][3:, col], ang, atol=1e-5), (c.name, kin.joint_names[col])
    # and J is those rows reduced by the contact models, in docs/method.md, conventions order
    m = grasp_matrices(spec)
    J = np.vstack([selection(c.model, np.asarray(c.normal)).T @ d for c, d in zip(spec.contacts, D, strict=True)])
    assert np.allclose(m.J, J)


def test_power_grasp_is_defective_and_fingertip_grasp_is_not():
    power, tips = solver.analyse(example("allegro-power")), solver.analyse(example("allegro-fingertip"))
    assert power["p"] > 0 and power["e"] + power["p"] == power["h"]
    assert tips["p"] == 0 and tips["e"] == tips["h"] == 6
    assert power["q"] == tips["q"] == 16
    assert power["joint_names"][0] == "joint_0.0"


def test_the_hand_examples_solve_and_name_joints_by_their_urdf_names():
    r = solver.solve(example("allegro-power"))
    assert r["status"] == "optimal" and r["holds"]
    assert len(r["joint_displacement"]) == 16
    assert r["analysis"]["joint_names"] == [
        f"joint_{k}.0" for k in (0, 1, 2, 3, 12, 13, 14, 15, 4, 5, 6, 7, 8, 9, 10, 11)
    ]


def test_actuated_subset_and_per_joint_stiffness():
    spec = example("allegro-fingertip")
    names = [f"joint_{k}.0" for k in range(16)]
    spec["robot"] = spec["robot"] | {
        "actuated": names[:8],
        "joint_stiffness": {n: 2.0 + i for i, n in enumerate(names[:8])},
    }
    a = solver.analyse(spec)
    assert a["q"] == 8
    # the ring finger (8–11) and the thumb (12–15) held rigid: their tips can no longer squeeze
    assert a["p"] > 0


def _edit(name: str, path: str, value) -> dict:
    return edited(example(name), path, value)


@pytest.mark.parametrize(
    ("spec", "field", "message"),
    [
        (_edit("allegro-power", "contacts.0.link", "link_99.0"), "contacts[0].link", "no link 'link_99.0' in the URDF"),
        (
            _edit("allegro-power", "contacts.1.link", "index_tip"),
            "contacts[1].link",
            "no link 'index_tip' in the URDF; `graspopt links URDF` lists them",
        ),
        (
            _edit("allegro-power", "contacts.1.link", "link_3.0_tp"),
            "contacts[1].link",
            "no link 'link_3.0_tp' in the URDF; did you mean 'link_3.0_tip' or ",
        ),
        (
            _edit("allegro-power", "robot.configuration", {"joint_77.0": 0.1}),
            "robot.configuration.joint_77.0",
            "no joint 'joint_77.0' in the URDF",
        ),
        (_edit("allegro-power", "robot.urdf", "<robot name='x'><link></robot>"), "robot.urdf", "not a valid URDF"),
        (_edit("allegro-power", "robot.urdf", "graspopt:shadow_hand"), "robot.urdf", "no shipped robot 'shadow_hand'"),
        (_edit("allegro-power", "robot.base_link", "link_3.0"), "robot.base_link", "'link_3.0' moves with the joints"),
        (
            _edit("allegro-power", "robot.actuated", ["joint_0.0", "nope"]),
            "robot.actuated[1]",
            "no movable joint 'nope'",
        ),
        (_edit("allegro-power", "robot.joint_stiffness", None), "robot.joint_stiffness", "required unless"),
    ],
)
def test_urdf_errors_name_the_field(spec, field, message):
    with pytest.raises(SpecError) as info:
        parse_spec(spec)
    assert any(f == field and message in m for f, m in info.value.errors), info.value.errors


def test_mimic_joints_are_refused_clearly():
    urdf = PAPER_44.replace("</robot>", "") + (
        '<link name="l4"/><joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/>'
        '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j3"/></joint></robot>'
    )
    spec = paper_44_as_urdf()
    spec["robot"]["urdf"] = urdf
    with pytest.raises(SpecError, match=r"robot.urdf: mimic joints are not supported: j4"):
        parse_spec(spec)


def test_cli_reads_a_urdf_file_and_the_service_refuses_paths(tmp_path):
    path = tmp_path / "p44.urdf"
    path.write_text(PAPER_44)
    spec = paper_44_as_urdf()
    spec["robot"]["urdf"] = str(path)
    r = subprocess.run(
        [sys.executable, "-m", "graspopt.cli", "analyse", "-"],
        input=json.dumps(spec),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["e"] == 3

    from fastapi.testclient import TestClient
    from graspopt.service.app import create_app
    from graspopt.service.settings import Settings

    with TestClient(create_app(Settings(access_log=False))) as c:
        res = c.post("/v1/solve", json=spec)
        assert res.status_code == 422
        assert res.json()["errors"][0]["field"] == "robot.urdf"
        assert "not a file path" in res.json()["errors"][0]["message"]
        batch = c.post("/v1/solve/batch", json={"specs": [spec]}).json()["results"][0]
        assert batch["status_code"] == 422 and batch["error"]["errors"][0]["field"] == "robot.urdf"
        assert c.post("/v1/solve", json=example("allegro-power")).status_code == 200
        assert c.post("/v1/solve", json=paper_44_as_urdf()).status_code == 200


def test_without_pinocchio_the_urdf_form_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)  # as if not installed: import raises ImportError
    from graspopt.solver.kinematics.urdf import model_of

    model_of.cache_clear()  # parsed models are cached: parse afresh, without pinocchio
    text = r"robot: the URDF form needs pinocchio \(pip install 'graspopt\[urdf\]'\); importing it failed: .*pinocchio"
    with pytest.raises(SpecError, match=text):
        parse_spec(paper_44_as_urdf())


def test_only_a_local_caller_may_name_a_urdf_file(tmp_path):
    path = tmp_path / "p44.urdf"
    path.write_text(PAPER_44)
    spec = paper_44_as_urdf()
    spec["robot"]["urdf"] = str(path)
    assert parse_spec(spec).q == 3  # the Python API (and the CLI) read it
    with pytest.raises(ValidationError, match="robot.urdf: give the URDF text or a shipped robot"):
        solver.GraspSpec.model_validate(spec)  # what the service does with a request body


def _paper_44_with_joint_2(kind: str, angle: float = 0.0) -> dict:
    urdf = PAPER_44.replace(_joint("j2", "l1", "l2", (0, 3 * A, 0)), _joint("j2", "l1", "l2", (0, 3 * A, 0), kind))
    spec = paper_44_as_urdf()
    spec["robot"] = spec["robot"] | {"urdf": urdf, "configuration": {"j2": angle}}
    return spec


@pytest.mark.parametrize("kind", ["continuous", "prismatic"])
def test_continuous_and_prismatic_joints_match_the_geometry_form(kind):
    """Joint 2 of 4.4 as a continuous or a prismatic joint, in both forms."""
    geo = example("paper-4.4")
    if kind == "prismatic":
        geo["joints"][1]["type"] = "prismatic"
    ju = grasp_matrices(parse_spec(_paper_44_with_joint_2(kind))).J
    assert np.allclose(ju, grasp_matrices(parse_spec(geo)).J, atol=1e-12)


def test_a_continuous_joint_takes_its_angle_like_a_revolute_one():
    # pinocchio stores a continuous joint as (cos, sin): the configuration is still an angle [rad]
    a = grasp_matrices(parse_spec(_paper_44_with_joint_2("continuous", 0.3))).J
    b = grasp_matrices(parse_spec(_paper_44_with_joint_2("revolute", 0.3))).J
    assert np.allclose(a, b, atol=1e-12)
    assert not np.allclose(a, grasp_matrices(parse_spec(_paper_44_with_joint_2("revolute", 0.0))).J)


@pytest.mark.parametrize(
    ("urdf", "message"),
    [
        (chain(300), "robot.urdf: a kinematic chain of 300 joints, more than the 256 accepted"),
        (chain(1100), "robot.urdf: 1101 links, more than the 1024 accepted"),
        (chain(300, "revolute"), "robot.urdf: 300 movable joints, more than the 256 accepted"),
    ],
)
def test_urdfs_that_would_crush_the_parser_are_refused_as_oversized_before_it_runs(urdf, message):
    with pytest.raises(SpecError) as info:
        parse_spec(on_robot(urdf))
    assert str(info.value) == message and info.value.oversized


def test_urdf_declarations_and_broken_xml_are_refused():
    bomb = '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="r"><link name="&a;"/></robot>'
    with pytest.raises(SpecError, match="robot.urdf: DOCTYPE and ENTITY declarations are not accepted"):
        parse_spec(on_robot(bomb))
    with pytest.raises(SpecError, match="robot.urdf: not a valid URDF: mismatched tag"):
        parse_spec(on_robot("<robot name='r'><link name='a'></robot>"))


def test_a_urdf_with_one_movable_joint_solves():
    r = solver.solve(on_robot(chain(1, "revolute"), link="l1"))
    assert r["status"] == "optimal" and r["analysis"]["q"] == 1


def test_mimic_joints_are_found_on_the_parsed_urdf():
    urdf = chain(2, "revolute").replace("</joint></robot>", '<mimic joint="j0"/></joint></robot>')
    with pytest.raises(SpecError, match="robot.urdf: mimic joints are not supported: j1"):
        parse_spec(on_robot(urdf))


def test_the_urdf_scan_is_linear_in_the_text():
    import time

    from graspopt.solver.kinematics.urdf_scan import scan

    # the 72 KB body that once stalled the service for 6 s, grown to 3.9 MB: a comment inside a joint
    joint = '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><!-- ' + "<joint x " * 430_000
    text = f'<robot name="r"><link name="a"/><link name="b"/>{joint} --></joint></robot>'
    start = time.perf_counter()
    assert scan(text).movable == 1
    assert time.perf_counter() - start < 2.0


def test_a_thumb_left_at_zero_below_its_lower_limit_is_refused_naming_it_and_its_range():
    """A newcomer's Allegro spec that leaves the thumb's rotation out of the configuration: 0 rad
    is below its URDF lower limit, so the spec is refused when read, not solved into nonsense."""
    from graspopt import solver
    from graspopt.solver.model.examples import example

    spec = example("allegro-power")
    del spec["robot"]["configuration"]["joint_12.0"]
    with pytest.raises(solver.SpecError) as info:
        solver.parse_spec(spec)
    assert str(info.value) == (
        "robot.configuration.joint_12.0: outside the URDF's joint limits: joint_12.0 0 rad (left out of "
        "robot.configuration, so 0) is outside [0.263, 1.396] rad. Give values within them in robot.configuration "
        '(e.g. {"joint_12.0": 0.263}), or set robot.joint_limits to ignore'
    )
    spec["robot"]["joint_limits"] = "ignore"
    assert solver.parse_spec(spec).robot.configuration.get("joint_12.0") is None


def test_a_relative_urdf_path_is_the_file_beside_the_spec(tmp_path):
    """robot.urdf: "p44.urdf" in a spec file means the URDF beside it, from any working directory;
    from stdin it is the working directory's."""
    folder = tmp_path / "grasps"
    folder.mkdir()
    (folder / "p44.urdf").write_text(PAPER_44)
    spec = paper_44_as_urdf()
    spec["robot"]["urdf"] = "p44.urdf"
    (folder / "p44.json").write_text(json.dumps(spec))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    def analyse(arg: str, cwd: Path, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "graspopt.cli", "analyse", arg], input=stdin,
                              capture_output=True, text=True, cwd=cwd)  # fmt: skip

    r = analyse(str(folder / "p44.json"), elsewhere)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["e"] == 3
    r = analyse("-", elsewhere, json.dumps(spec))  # stdin: the working directory's, which has none
    assert r.returncode == 2 and r.stderr.startswith("graspopt: invalid spec: robot.urdf: p44.urdf: No such file")
    assert analyse("-", folder, json.dumps(spec)).returncode == 0


def test_graspopt_links_matches_pinocchios_placements():
    """Every link of the shipped Allegro at a configuration, in the root frame: pinocchio's own."""
    import pinocchio as pin
    from graspopt.solver.kinematics.urdf import model_of, urdf_text

    configuration = {"joint_1.0": 0.9, "joint_12.0": 0.5, "joint_13.0": 0.4}
    r = subprocess.run(
        [sys.executable, "-m", "graspopt.cli", "links", "graspopt:allegro_right_hand",
         "--configuration", json.dumps(configuration), "--format", "json"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    frames = {f["link"]: f for f in json.loads(r.stdout)}
    model = model_of(urdf_text("graspopt:allegro_right_hand"))
    data = model.createData()
    q = pin.neutral(model)
    for name, value in configuration.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(model, data, q)
    bodies = [f for f in model.frames if f.type == pin.FrameType.BODY]
    assert list(frames) == [f.name for f in bodies]
    for k, f in enumerate(model.frames):
        if f.type == pin.FrameType.BODY:
            np.testing.assert_allclose(frames[f.name]["position"], data.oMf[k].translation, atol=1e-12)
            np.testing.assert_allclose(frames[f.name]["rotation"], data.oMf[k].rotation, atol=1e-12)
    # a joint left at 0 below its limit is refused, naming it, as in a spec
    r = subprocess.run([sys.executable, "-m", "graspopt.cli", "links", "graspopt:allegro_right_hand"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2
    # the fix in the command's own words: its option, not a spec field, and values that work
    assert r.stderr.strip().endswith(
        "joint_12.0 0 rad (left out of --configuration, so 0) is outside [0.263, 1.396] rad. Give values within "
        'them in --configuration (e.g. {"joint_12.0": 0.263}), or pass --joint-limits ignore'
    )
    fixed = subprocess.run([sys.executable, "-m", "graspopt.cli", "links", "graspopt:allegro_right_hand",
                            "--configuration", '{"joint_12.0": 0.263}'], capture_output=True, text=True)  # fmt: skip
    assert fixed.returncode == 0, fixed.stderr


def test_a_shipped_robots_name_given_as_a_path_says_how_to_name_it(tmp_path):
    spec = _edit("allegro-power", "robot.urdf", "allegro_right_hand")
    with pytest.raises(SpecError) as info:
        solver.parse_spec(json.dumps(spec))  # a local caller: robot.urdf may be a path
    ((field, said),) = info.value.errors
    assert field == "robot.urdf"
    assert said == "allegro_right_hand: No such file or directory; the shipped robot is graspopt:allegro_right_hand"


def test_a_contact_on_the_wrong_link_is_named_with_the_link_it_is_on():
    """The index contact typed on the ring fingertip: far from that link's collision geometry, and
    on the index's own: a check, which names the link it is on. The shipped grasps raise none."""
    for name in ("allegro-power", "allegro-fingertip"):
        assert solver.solve(example(name))["checks"] == [], name
    spec = example("allegro-fingertip")
    assert spec["contacts"][0]["link"] == "link_3.0_tip" and spec["contacts"][2]["link"] == "link_11.0_tip"
    spec["contacts"][0]["link"] = "link_11.0_tip"
    r = solver.solve(spec)
    (check,) = r["checks"]
    assert check["field"] == "contacts[0].link"
    assert check["message"].startswith("contact l3.0_tip is 8.69 cm from link link_11.0_tip's collision geometry;")
    assert check["message"].endswith("from link_3.0's: is it on link_3.0?")
    assert r["message"].startswith("check the spec (contacts[0].link; see checks)")
