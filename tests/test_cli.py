"""The ``graspopt`` command: real processes, real files, real stdin."""

from __future__ import annotations

import json

import pytest
from graspopt.solver.model.examples import example, example_names

from .cli import graspopt


def test_example_lists_and_prints_specs():
    r = graspopt("example")
    assert r.returncode == 0
    lines = r.stdout.splitlines()  # each with its description's first sentence
    assert [line.split()[0] for line in lines] == example_names()
    assert lines[example_names().index("paper-4.1-capped")].endswith("with its normal forces capped at 2 N: infeasible")
    r = graspopt("example", "paper-4.4")
    assert json.loads(r.stdout) == example("paper-4.4")


def test_analyse_a_file_and_stdin_agree(tmp_path):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(example("paper-4.4")))
    from_file = json.loads(graspopt("analyse", str(path)).stdout)
    from_stdin = json.loads(graspopt("analyse", "-", stdin=path.read_text()).stdout)
    assert from_file == from_stdin
    assert (from_file["e"], from_file["p"]) == (3, 3)
    assert set(from_file) >= {
        "l",
        "q",
        "rank_G",
        "h",
        "e",
        "p",
        "E",
        "P",
        "rank_tolerance",
        "unresisted_object_motions",
    }


def test_analyse_table_is_readable():
    r = graspopt("analyse", "-", "--format", "table", stdin=json.dumps(example("paper-4.1")))
    assert r.returncode == 0
    assert "h = 6    e = 1    p = 5" in r.stdout
    assert "c3.mn" in r.stdout


def _bad_spec() -> str:
    spec = example("paper-4.1")
    spec["contacts"][2]["normal"] = [0, 0, 0]
    return json.dumps(spec)


@pytest.mark.parametrize(
    ("args", "stdin", "message"),
    [
        (("analyse", "-"), _bad_spec(), "graspopt: invalid spec: contacts[2].normal: must be a non-zero vector"),
        (
            ("analyse", "-"),
            "{oops",
            "graspopt: error: -: not valid JSON: unexpected character, expected a string key: line 1 column 2 (char 1)",
        ),
        (("analyse", "/no/such/spec.json"), None, "graspopt: error: /no/such/spec.json: No such file or directory"),
        (
            ("example", "paper-9.9"),
            None,
            "graspopt: error: unknown example 'paper-9.9'; known: allegro-fingertip, allegro-power, bad-normal, mujoco-parallel-jaw-soft, mujoco-three-finger-box, paper-4.1, paper-4.1-capped, paper-4.1-preloaded, paper-4.1-small-motion, paper-4.2, paper-4.3, paper-4.4, paper-4.4-small-motion, parallel-jaw, parallel-jaw-flipped",
        ),
    ],
)
def test_errors_are_one_line_and_exit_non_zero(args, stdin, message):
    r = graspopt(*args, stdin=stdin)
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.splitlines() == [message]


def test_solve_gives_the_python_apis_answer():
    from graspopt import solver

    spec = example("paper-4.4")
    r = graspopt("solve", "-", stdin=json.dumps(spec))
    assert r.returncode == 0
    cli = json.loads(r.stdout)
    api = solver.solve(spec)
    assert cli["status"] == api["status"] == "optimal"
    assert cli["t"] == pytest.approx(api["t"], abs=1e-6)
    assert cli["margin"] == pytest.approx(api["margin"], abs=1e-6)


def test_solve_table_names_the_contact_that_slips():
    r = graspopt("solve", "-", "--format", "table", stdin=json.dumps(example("paper-4.1")))
    assert r.returncode == 0
    assert "does NOT hold" in r.stdout
    assert "<- slips first" in r.stdout


def test_solve_with_an_unusable_backend_is_one_line():
    spec = example("paper-4.1") | {"solver": "osqp"}
    r = graspopt("solve", "-", stdin=json.dumps(spec))
    assert r.returncode == 2
    assert r.stderr.splitlines() == [
        "graspopt: error: solver 'osqp' takes linear constraints only: "
        "use friction_model {'kind': 'pyramid'}, or solver 'clarabel' for the exact cones"
    ]


def test_file_and_format_mistakes_are_one_line_with_exit_2(tmp_path):
    spec = json.dumps(example("paper-4.4"))
    cases = [
        (
            ("plot", "-", "-o", str(tmp_path / "g.jpg")),
            spec,
            f"graspopt: error: {tmp_path / 'g.jpg'}: cannot write a jpg picture; give png or svg",
        ),
        (
            ("plot", "-", "-o", str(tmp_path / "g")),
            spec,
            f"graspopt: error: {tmp_path / 'g'}: cannot write a suffix-less picture; give png or svg",
        ),
        (
            ("plot", "-", "-o", str(tmp_path / "no" / "g.png")),
            spec,
            f"graspopt: error: {tmp_path / 'no' / 'g.png'}: No such file or directory",
        ),
        (
            ("plot", "--bench", str(tmp_path / "none.csv"), "-o", str(tmp_path / "b.png")),
            None,
            f"graspopt: error: {tmp_path / 'none.csv'}: No such file or directory (run graspopt bench first)",
        ),
        (
            ("plot", "--bench", str(tmp_path / "none.csv"), "-o", str(tmp_path / "b.svg")),
            None,
            f"graspopt: error: {tmp_path / 'b.svg'}: cannot write a svg picture; give png",
        ),
        (
            ("bench", "--batch-lines", "10", "--out", str(tmp_path)),
            None,
            "graspopt: error: --batch-lines: give more than 64 lines (the steady clock starts there), or 0",
        ),
    ]
    (tmp_path / "junk.csv").write_text("case,contacts\nx,not-a-number\n")
    cases.append(
        (
            ("plot", "--bench", str(tmp_path / "junk.csv"), "-o", str(tmp_path / "b.png")),
            None,
            f"graspopt: error: {tmp_path / 'junk.csv'}: not a benchmark CSV written by graspopt bench (could not convert string to float: 'not-a-number')",
        )
    )
    for args, stdin, message in cases:
        r = graspopt(*args, stdin=stdin)
        assert (r.returncode, r.stderr.splitlines()) == (2, [message]), args


def test_version_and_help_read_cleanly():
    from importlib.metadata import version

    r = graspopt("--version")
    assert (r.returncode, r.stdout.strip()) == (0, f"graspopt {version('graspopt')}")
    r = graspopt("--help")
    assert r.returncode == 0 and "``" not in r.stdout and "graspopt example paper-4.4 | graspopt solve -" in r.stdout


def test_solve_with_every_internal_force_free():
    spec = json.dumps(example("paper-4.1"))
    active = json.loads(graspopt("solve", "-", stdin=spec).stdout)
    internal = json.loads(graspopt("solve", "-", "--subspace", "internal", stdin=spec).stdout)
    assert not active["holds"] and internal["holds"]
    assert internal["joint_displacement"] is None and len(internal["y"]) == internal["analysis"]["h"]


def test_the_evaluate_table_shows_each_contacts_least_friction():
    r = graspopt(
        "evaluate", "-", "--format", "table", "--min-friction", stdin=json.dumps(example("paper-4.1-preloaded"))
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("  minimum friction, active: κ* = 0.07848"))
    assert lines[at + 1] == "    least μ per contact: c1 0.03924, c2 0.03924, c3 0.03924"  # κ* × μ = 0.07848 × 0.5


def test_the_design_table_tells_loads_with_equal_forces_apart_by_their_moments():
    loads = [[0, 0, -9.81, 0.02, 0, 0], [0, 0, -9.81, -0.02, 0, 0]]
    r = graspopt("design", "-", "--loads", json.dumps(loads), "--format", "table",
                 stdin=json.dumps(example("paper-4.1-preloaded")))  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith(("  load 0", "  load 1"))]
    assert "moment [N·m]" in r.stdout
    assert "(0.02, 0, 0)" in rows[0] and "(-0.02, 0, 0)" in rows[1]


def test_a_design_gain_within_round_off_reads_0():
    from graspopt.solver.design.design import _gain

    assert _gain(46.07603 + 1.169e-08, 46.07603) == 0.0
    assert _gain(46.07603 - 1.169e-08, 46.07603) == 0.0
    assert _gain(47.0, 46.0) == 1.0
