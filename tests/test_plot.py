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
from graspopt.service.app import app
from graspopt.solver.examples import example, example_names
from graspopt.solver.plot import draw, plot_grasp, render, view_direction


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
def test_the_figure_holds_the_forces_cones_and_flags(name):
    spec = example(name)
    r = solver.solve(spec)
    g = draw(spec, r)
    m = solver.grasp_matrices(solver.parse_spec(spec))
    for part, vector in r["parts"].items():
        forces = (m.wrench_map @ np.asarray(vector)).reshape(-1, 6)[:, :3]
        biggest = max(
            np.linalg.norm((m.wrench_map @ np.asarray(v)).reshape(-1, 6)[:, :3], axis=1).max()
            for v in r["parts"].values()
        )
        nonzero = [
            c["name"] for c, f in zip(spec["contacts"], forces, strict=True) if np.linalg.norm(f) > 1e-6 * biggest
        ]
        assert g.force_arrows[part] == nonzero, part
    assert g.cones == [c["name"] for c in spec["contacts"] if c["model"] in ("hard_finger", "soft_finger")]
    slipping = [c["name"] for c in r["contacts"] if c["margin"] is not None and c["margin"] < 0]
    assert g.flagged == slipping
    assert f"e = {r['analysis']['e']}, p = {r['analysis']['p']}" in g.caption
    assert ("holds" in g.caption) == r["holds"]
    texts = [t.get_text() for t in g.figure.axes[0].texts]
    for c in spec["contacts"]:
        assert f"{c['name']} @ {c['link'] or 'palm'}" in texts


def test_the_gripper_without_preload_is_flagged_and_with_preload_is_not():
    bare = draw(example("paper-4.1"))
    preloaded = draw(example("paper-4.1-preloaded"))
    assert "c2" in bare.flagged and "SLIPS" in bare.caption
    assert preloaded.flagged == [] and "holds" in preloaded.caption
    assert preloaded.force_arrows["preload"] and not bare.force_arrows["preload"]


def test_planar_grasps_are_seen_face_on():
    pts = np.array([[0.0, 0.0, 0.02], [0.0, 0.02, 0.03], [0.0, 0.02, 0.01], [0.0, 0.01, 0.02]])
    assert np.allclose(view_direction(pts), [1.0, 0.0, 0.0])


def test_cli_plot_writes_png_svg_and_the_benchmark_figure(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "graspopt.solver.cli", *args], capture_output=True, text=True, timeout=120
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
    from graspopt.solver import bench

    rows = [
        {
            "case": f"random-{n}",
            "contacts": n,
            "e": 1,
            **{m: 1e-4 * n for m in bench.METHODS},
            "clarabel_solve": 5e-5 * n,
            "fast_total": 1e-4 * n,
            "agree": True,
        }
        for n in (3, 8)
    ]
    bench.write_csv(rows, csv)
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
