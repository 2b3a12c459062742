"""The exported C library (docs/export.md) against solve(): its maps are solve()'s program and
read-out; the generated C, built with the system's compiler and
called through ctypes, gives the program's optimum, the same status and margin, compiles without
warnings and runs clean under the address and undefined-behaviour sanitizers."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from graspopt import solver
from graspopt.solver import SpecError, parse_spec
from graspopt.solver.embedded.export import Library, check, compile_bench, compile_library, export
from graspopt.solver.embedded.maps import export_maps, margins
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.optimisation.problem import load_displacement_of, parameters_of
from graspopt.solver.results.compiled import build
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.strategies import solve_specs

#: The shipped examples whose program can be exported (the rest are refused, below).
EXPORTABLE = ["paper-4.1", "paper-4.1-capped", "paper-4.1-preloaded", "paper-4.2", "paper-4.3", "paper-4.4",
              "paper-4.4-small-motion", "allegro-power", "mujoco-three-finger-box", "mujoco-parallel-jaw-soft"]  # fmt: skip


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(solve_specs(), st.booleans())
def test_the_maps_are_solves_program_and_read_out(spec, measured):
    """h and c as affine maps of the load and the measured forces are the program solve() states
    (its q and b at θ, rows reordered for QOCO); t and Δq as maps of y are solve()'s read-out of
    its own y. Exact identities: no solver's accuracy enters."""
    if measured:  # a state of measured forces: its preload held, Δq from it
        spec = spec | {"current_forces": np.linspace(-3.0, 3.0, parse_spec(spec).l).tolist()}
    s = parse_spec(spec)
    try:
        maps = export_maps(s)
    except SpecError:  # refused by name: checked below
        return
    compiled = build(grasp_of(s))
    d, pp = compiled.decomposition, compiled.clarabel.parametric
    w, forces = s.wrench(), s.current_forces
    tc = np.asarray(forces) if forces else np.zeros(s.l)
    t0, y0 = parameters_of(d, "active", w, forces)
    q, b, _ = pp.data(t0, y0, load_displacement_of(d, "active", w, forces))
    h = maps.h0 - maps.H_w @ w - maps.H_t @ tc
    fixed = maps.fixed_h0 - maps.fixed_H_w @ w - maps.fixed_H_t @ tc
    scale = 1.0 + float(np.abs(b).max(initial=0.0))
    np.testing.assert_allclose(np.sort(np.concatenate([h, fixed])), np.sort(b), atol=1e-12 * scale)
    np.testing.assert_allclose(
        maps.c0 + maps.C_w @ w + maps.C_t @ tc, q, atol=1e-12 * (1.0 + np.abs(q).max(initial=0.0))
    )
    want = solver.solve(spec)
    if want["status"] != "optimal":
        return
    y = np.asarray(want["y"])
    big = max(1.0, float(np.abs(want["t"]).max()))
    np.testing.assert_allclose(maps.T_w @ w + maps.T_t @ tc + maps.E @ y, want["t"], atol=1e-7 * big)
    if want["joint_displacement"] is not None:
        gain = max(float(np.abs(maps.D_y).sum(axis=1).max(initial=0.0)), 1e-12)
        np.testing.assert_allclose(maps.D_y @ y + maps.D_t @ tc, want["joint_displacement"], atol=1e-7 * big * gain)
    got = [m for m in margins(maps, np.asarray(want["t"])) if m is not None]
    if want["margin"] is not None:
        assert min(got) == pytest.approx(want["margin"], abs=1e-7 * big)


@pytest.mark.parametrize("name", EXPORTABLE)
def test_the_c_library_of_every_exportable_example_agrees(name, tmp_path):
    spec = solver.example(name)
    report = check(spec, export(spec, tmp_path, "grasp"))
    assert report["agree"], report
    assert report["static_bytes"] > 0


def _checked(spec: dict, folder: Path) -> dict | None:
    s = parse_spec(spec)
    try:
        exported = export(s, folder, "grasp")
    except SpecError:
        return None
    return check(s, exported, cases=10)


@settings(
    max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(solve_specs())
def test_the_c_library_never_answers_wrong_on_random_grasps(tmp_path, spec):
    """Random grasps of every contact model, under normal-force, torque and displacement limits:
    every answer the library gives is solve()'s (a run may yet find one where it finds none:
    docs/export.md, the check)."""
    report = _checked(spec, tmp_path / "x")
    assert report is None or report["safe"], report


@settings(
    max_examples=8,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(solve_specs())
def test_the_c_library_agrees_on_a_fixed_set_of_random_grasps(tmp_path, spec):
    """The same eight random grasps every run: the library answers every load solve() answers
    (docs/export.md, the check)."""
    report = _checked(spec, tmp_path / "x")
    assert report is None or report["agree"], report


def test_a_load_no_grasp_can_hold_gives_the_infeasible_status(tmp_path):
    spec = solver.example("paper-4.1-capped")  # its normal forces capped at 2 N under its weight
    exported = export(spec, tmp_path, "capped")
    lib = Library(compile_library(exported), exported)
    w = parse_spec(spec).wrench()
    assert solver.solve(spec)["status"] == "infeasible"
    got = lib.solve(w)
    assert got["status"] == "infeasible" and not got["holds"] and got["margin"] is None
    assert got["t"] == [0.0] * len(got["t"])  # zeroed, never the solver's last iterate


def test_a_far_load_whose_iterate_diverges_is_infeasible(tmp_path):
    """A hypothesis case (tests/cases/export-diverging.json: a random grasp of four contacts, its
    forces measured, under a far load its normal-force and torque limits cannot meet, by 79 N): QOCO, which has no
    certificate of infeasibility, called it solved at 1e-10 with a primal residual of 103 N, its
    iterate grown to an objective of 3e12. An answer is kept only where the limits hold."""
    case = json.loads((Path(__file__).parent / "cases" / "export-diverging.json").read_text())
    exported = export(case, tmp_path, "far")
    lib = Library(compile_library(exported), exported)
    assert solver.solve(case)["status"] == "infeasible"
    got = lib.solve(parse_spec(case).wrench(), case["current_forces"])
    assert got["status"] == "infeasible" and got["margin"] is None
    assert got["t"] == [0.0] * len(got["t"])


def test_the_c_runs_clean_under_the_sanitizers(tmp_path):
    spec = solver.example("mujoco-parallel-jaw-soft")
    exported = export(spec, tmp_path, "jaw")
    bench = compile_bench(exported, sanitize=True)
    done = subprocess.run([str(bench), "500"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "runtime error" not in done.stderr and "ERROR" not in done.stderr, done.stderr
    assert json.loads(done.stdout)["status"] == 0


@pytest.mark.skipif(shutil.which("cmake") is None, reason="CMake is not installed (.ci/run installs it)")
def test_the_cmake_build_has_no_warning_of_ours(tmp_path):
    exported = export(solver.example("paper-4.4"), tmp_path / "src", "paper44")
    build = tmp_path / "build"
    for command in (["cmake", "-S", str(exported.directory), "-B", str(build)], ["cmake", "--build", str(build)]):
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stdout + done.stderr
        assert "warning" not in (done.stdout + done.stderr).lower(), done.stdout + done.stderr
    out = json.loads(subprocess.run([str(build / "paper44_bench"), "200"], capture_output=True, text=True).stdout)
    assert out["status"] == 0 and out["median_s"] > 0


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"solver": "osqp", "friction_model": {"kind": "pyramid"}}, r"solver: cannot be exported: 'osqp'"),
        ({"limits": {"normal_force": [0, None]}}, r"limits: cannot be exported: the objective is unbounded"),
    ],
)
def test_what_cannot_be_exported_is_refused_by_name(edit, message, tmp_path):
    with pytest.raises(SpecError, match=message):
        export(solver.example("paper-4.4") | edit, tmp_path, "grasp")
    with pytest.raises(SpecError, match=r"limits: cannot be exported: redundant joints"):
        export(solver.example("allegro-fingertip"), tmp_path, "grasp")
    with pytest.raises(SpecError, match=r"name: must be a C identifier"):
        export(solver.example("paper-4.4"), tmp_path, "4grasp")


def test_the_cli_exports_and_checks(tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(solver.example("paper-4.4")))
    done = subprocess.run([sys.executable, "-m", "graspopt.cli", "export", str(spec), "-o", str(tmp_path / "out"),
                           "--name", "paper44", "--check"], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["check"]["agree"] and "paper44.h" in out["files"] and out["bench"]["median_s"] > 0
    assert (Path(out["directory"]) / "qoco" / "qoco_custom.c").is_file()
    bad = subprocess.run([sys.executable, "-m", "graspopt.cli", "export", str(spec), "-o", str(tmp_path / "o"),
                          "--name", "a-b"], capture_output=True, text=True, timeout=300)  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.startswith("graspopt: invalid spec: name: must be a C identifier")
