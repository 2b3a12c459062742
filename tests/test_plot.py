"""Pictures: every paper example to PNG and SVG, and the figure holds what it should."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from fastapi.testclient import TestClient
from graspopt import solver
from graspopt.plots.grasp import draw, plot_grasp, render, view_direction
from graspopt.service.app import app
from graspopt.solver.model.examples import example, example_names

from tests.strategies import opposed


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.parametrize("name", [n for n in example_names() if n.startswith("paper") and n != "paper-4.1-capped"])
def test_every_example_renders_to_png_and_svg(name):
    fig = draw(example(name)).figure
    w, h = png_size(render(fig, "png"))
    assert 600 <= w <= 2000 and 400 <= h <= 1500
    root = ET.fromstring(render(fig, "svg"))
    assert root.tag.endswith("svg")
    assert float(root.get("width", "0").rstrip("pt")) > 300


@pytest.mark.parametrize("name", [n for n in example_names() if n != "bad-normal"])
def test_the_figure_holds_the_forces_cones_flags_and_labels(name):
    spec = example(name)
    r = solver.solve(spec)
    g = draw(spec, r, parts=True)
    m = solver.grasp_matrices(solver.parse_spec(spec))
    for part, vector in r["parts"].items():
        forces = (m.wrench_map @ np.asarray(vector)).reshape(-1, 6)[:, :3]
        biggest = max(
            [np.linalg.norm(c["force"]) for c in r["contacts"]]
            + [
                np.linalg.norm((m.wrench_map @ np.asarray(v)).reshape(-1, 6)[:, :3], axis=1).max()
                for v in r["parts"].values()
            ]
        )
        nonzero = [
            c["name"] for c, f in zip(spec["contacts"], forces, strict=True) if np.linalg.norm(f) > 1e-6 * biggest
        ]
        assert g.force_arrows[part] == nonzero, part
        assert (f"{part} part" in g.legend) == bool(nonzero)  # a legend only of what is drawn
    assert g.cones == [c["name"] for c in spec["contacts"] if c["model"] in ("hard_finger", "soft_finger")]
    slipping = [c["name"] for c in r["contacts"] if c["margin"] is not None and c["margin"] < 0]
    assert g.flagged == slipping
    assert f"e = {r['analysis']['e']}, p = {r['analysis']['p']}" in g.caption
    assert ("holds" in g.caption) == r["holds"]
    assert ("outside the linear model" in g.caption) == (r["validity"]["linear_model_ok"] is False)
    texts = [t.get_text() for t in g.figure.axes[0].texts]
    assert [c["name"] for c in spec["contacts"]] == [t for t in texts if t in g.labels]
    assert f"{g.scale_bar:g} N" in texts and g.scale_bar > 0


@pytest.mark.parametrize("name", ["paper-4.1", "paper-4.4", "allegro-power", "allegro-fingertip"])
def test_arrows_are_to_one_scale_from_the_grasps_size_and_labels_stand_apart(name):
    from graspopt.plots.scene import scene_of

    spec = solver.parse_spec(example(name))
    g = draw(spec)
    extent = scene_of(spec).extent
    assert max(*g.total_arrows.values(), g.load_arrow) == pytest.approx(0.3 * extent)  # the load's included
    r = solver.solve(spec)
    for c in r["contacts"]:  # every arrow is its force at the one stated scale
        if c["name"] in g.total_arrows:
            assert g.total_arrows[c["name"]] * g.newtons_per_metre == pytest.approx(np.linalg.norm(c["force"]))
    biggest = max(*(np.linalg.norm(c["force"]) for c in r["contacts"]), np.linalg.norm(spec.load.force))
    assert 0.2 * biggest <= g.scale_bar <= 0.5 * biggest  # a round force of the size of the arrows
    names = list(g.labels.values())
    closest = min(np.linalg.norm(a - b) for i, a in enumerate(names) for b in names[i + 1 :])
    assert closest >= 0.1 * extent  # no two names on top of each other


def test_a_two_jaw_squeeze_is_drawn_as_two_arrows_that_do_not_cross():
    spec = opposed([0, 0, -9.81], "hard_finger", 0.03, ("left", "right")) | {"current_forces": [0, 40, 0, 0, -40, 0]}
    g = draw(spec)
    assert g.flagged == [] and "holds" in g.caption
    assert g.total_arrows["left"] + g.total_arrows["right"] < 0.06  # each stops short of the middle
    assert g.legend == [
        "object (hull of the contacts)",
        "load on the object (force)",
        "contact force on the object",
        "friction cones",
        "hard_finger",
    ]
    # the object between the jaws, the load at the reference point to the forces' scale
    assert g.object_faces == 1 and g.load_arrow == pytest.approx(9.81 / g.newtons_per_metre)
    # the two jaws tie for the worst margin: the caption names both
    assert "(left and right)" in g.caption


def test_the_urdf_hand_is_drawn_link_to_link():
    g = draw(example("allegro-power"))
    assert g.limbs >= 16 and "limbs" in g.legend and "revolute joints" in g.legend
    assert "prismatic joints" not in g.legend and g.object_faces > 4  # a solid: the hull's triangles


def test_the_legend_marks_each_kind_of_joint_as_it_is_drawn():
    g = draw(example("parallel-jaw"))  # two prismatic jaws: diamonds, and a legend diamond
    assert "prismatic joints" in g.legend and "revolute joints" not in g.legend
    (entry,) = [h for h in g.figure.legends[0].legend_handles if h.get_label() == "prismatic joints"]
    assert entry.get_marker() == "D"


def test_planar_grasps_are_seen_face_on():
    pts = np.array([[0.0, 0.0, 0.02], [0.0, 0.02, 0.03], [0.0, 0.02, 0.01], [0.0, 0.01, 0.02]])
    assert np.allclose(view_direction(pts), [1.0, 0.0, 0.0])


def test_cli_plot_writes_png_svg_and_the_benchmark_figure(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "graspopt.cli", *args], capture_output=True, text=True, timeout=120
        )

    spec = tmp_path / "paper-4.4.json"
    spec.write_text(json.dumps(example("paper-4.4")))
    bad = tmp_path / "bad-normal.json"
    bad.write_text(json.dumps(example("bad-normal")))
    r = run("plot", str(spec), "-o", str(tmp_path / "g.svg"))
    assert r.returncode == 0, r.stderr
    assert ET.parse(tmp_path / "g.svg").getroot().tag.endswith("svg")
    r = run("plot", str(spec), "-o", str(tmp_path / "g.png"))
    assert png_size((tmp_path / "g.png").read_bytes())[0] > 600
    csv = tmp_path / "solve.csv"
    from graspopt.bench import solve as bench

    rows = [
        {
            "case": f"random-{n}",
            "contacts": n,
            "e": 1,
            **{m: 1e-4 * n for m in bench.METHODS},
            "clarabel_solve": 5e-5 * n,
            "fast_total": 1e-4 * n,
            "agree": True,
            "pipeline": None if n == 8 else 2e-3,  # a column a method left empty, as bench's rows have them
            "pipeline_agree": None if n == 8 else True,
            "export": 3e-5 * n,
        }
        for n in (3, 8)
    ]
    bench.write_csv(rows, csv)
    from graspopt.bench.timing import read_csv

    assert read_csv(csv) == rows  # numbers, booleans and empty cells back as they were written
    r = run("plot", "--bench", str(csv), "-o", str(tmp_path / "bench.png"))
    assert r.returncode == 0, r.stderr
    assert png_size((tmp_path / "bench.png").read_bytes())[0] > 600
    r = run("plot", str(bad), "-o", str(tmp_path / "x.png"))
    assert r.returncode == 2
    assert r.stderr.splitlines() == ["graspopt: invalid spec: contacts[2].normal: must be a non-zero vector"]


@pytest.fixture(scope="module")
def client():
    with TestClient(app) as c:
        yield c


def test_service_plot_answers_svg_and_png(client):
    r = client.post("/v1/plot", json=example("paper-4.2"))
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    assert ET.fromstring(r.content).tag.endswith("svg")
    r = client.post("/v1/plot?format=png", json=example("paper-4.2"))
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    assert png_size(r.content)[0] > 600
    assert plot_grasp(example("paper-4.2"), "png")[:8] == r.content[:8]


def test_service_plot_refuses_bad_input_as_solve_does(client):
    bad = example("paper-4.2")
    bad["contacts"][0]["link"] = "nope"
    a, b = client.post("/v1/plot", json=bad), client.post("/v1/solve", json=bad)
    assert a.status_code == b.status_code == 422
    assert a.json() == b.json()
    r = client.post("/v1/plot?format=gif", json=example("paper-4.2"))
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "query.format"
