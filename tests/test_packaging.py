"""What `pip install graspopt` gives: one import name, the shipped data, a console script."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_the_wheel_adds_one_top_level_name_and_ships_its_data(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    top = sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(".dist-info") and p.name != "bin")
    assert top == ["graspopt"]
    assert sorted(p.name for p in (tmp_path / "graspopt").iterdir() if p.name != "__pycache__") == ["service", "solver"]
    # every subpackage of the source is in the wheel (pyproject lists them one by one)
    for source in ("solver", "service"):
        for init in (ROOT / source).rglob("__init__.py"):
            assert (tmp_path / "graspopt" / init.relative_to(ROOT)).is_file(), f"{init.parent} is not in the wheel"
    for page in ("index.html", "viewer.js", "viewer.css"):  # the viewer's own files
        assert (tmp_path / "graspopt" / "service" / "viewer" / page).is_file(), page
    data = tmp_path / "graspopt" / "solver" / "data"
    assert (data / "paper-4.1-preloaded.json").is_file()
    assert (data / "robots" / "allegro_right_hand.urdf").is_file()
    # the installed copy runs on its own, from elsewhere, without the repository on the path
    code = (
        "from graspopt.solver.model.examples import example, example_names; from graspopt.solver.quality import evaluate; "
        "evaluate(example('paper-4.4')); print(len(example_names()))"
    )
    out = subprocess.run(
        [sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(tmp_path)!r}); {code}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    )
    assert int(out.stdout) >= 10
