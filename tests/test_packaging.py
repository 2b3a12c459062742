"""What `pip install graspopt` gives: one import name, the shipped data, a console script."""

from __future__ import annotations

import re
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
    inside = sorted(p.name for p in (tmp_path / "graspopt").iterdir() if p.name != "__pycache__")
    assert inside == ["__init__.py", "batch", "bench", "cli", "mujoco", "plots", "service", "solver"]
    # every subpackage of the source is in the wheel (pyproject lists them one by one)
    for source, package in (("delivery", ""), ("solver", "solver"), ("service", "service")):
        for init in (ROOT / source).rglob("__init__.py"):
            placed = tmp_path / "graspopt" / package / init.relative_to(ROOT / source)
            assert placed.is_file(), f"{init.parent} is not in the wheel"
    for page in ("index.html", "viewer.js", "viewer.css"):  # the viewer's own files
        assert (tmp_path / "graspopt" / "service" / "viewer" / page).is_file(), page
    data = tmp_path / "graspopt" / "solver" / "data"
    assert (data / "paper-4.1-preloaded.json").is_file()
    assert (data / "robots" / "allegro_right_hand.urdf").is_file()
    assert (tmp_path / "graspopt" / "mujoco" / "scenes" / "three-finger-box.xml").is_file()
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


#: What the numerics must not bring: the service's, the pictures' and the cluster's dependencies.
DELIVERY_ONLY = {"fastapi", "starlette", "uvicorn", "pebble", "plotly", "matplotlib", "ray", "mujoco", "qocogen"}


def _requirement_closure(names: list[str]) -> set[str]:
    """The distributions ``pip install`` brings for these requirements (no extras), read from the
    installed packages' own metadata."""
    from importlib.metadata import PackageNotFoundError, requires

    from packaging.requirements import Requirement

    seen: set[str] = set()
    todo = list(names)
    while todo:
        name = todo.pop().lower().replace("_", "-")
        if name in seen:
            continue
        seen.add(name)
        try:
            listed = requires(name) or []
        except PackageNotFoundError:
            continue  # a platform-only requirement not installed here
        for line in listed:
            r = Requirement(line)
            if r.marker is None or r.marker.evaluate({"extra": ""}):
                todo.append(r.name)
    return seen


def test_the_core_install_brings_none_of_the_delivery_dependencies():
    import tomllib

    from packaging.requirements import Requirement

    core = [
        Requirement(r).name for r in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    ]
    closure = _requirement_closure(core)
    assert "numpy" in closure and "clarabel" in closure  # the walk reads the metadata
    assert closure & DELIVERY_ONLY == set()


def test_a_solve_imports_none_of_the_delivery_dependencies():
    code = (
        "import sys, graspopt.solver as s; s.solve(s.example('paper-4.4')); s.solve(s.example('allegro-power')); "
        f"print(sorted(m for m in {sorted(DELIVERY_ONLY)!r} if m in sys.modules))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert r.stdout.strip() == "[]"


def test_the_version_and_the_examples_import_no_numerics():
    code = (
        "import sys\nfrom graspopt.cli import main\ntry:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
        "print('numpy' in sys.modules, 'pydantic' in sys.modules)\n"
        "main(['example']); print('numpy' in sys.modules, 'scipy' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    said = r.stdout.splitlines()
    assert said[1] == "False False" and said[-1] == "False False", r.stdout


def test_the_installed_package_wins_over_a_folder_of_its_name(tmp_path):
    """From the parent of a clone named graspopt, the clone is a folder without __init__.py
    (and without compiled kernels): the import system must take the installed package."""
    clone = tmp_path / "graspopt"
    for folder in ("solver/kernels", "service", "delivery"):
        (clone / folder).mkdir(parents=True)
    (clone / "solver" / "kernels" / "__init__.py").write_text("")
    code = "import graspopt.solver as s; print(s.solve(s.example('paper-4.4'))['status'])"
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "optimal", r.stderr[-500:]


def test_a_missing_kernel_says_what_to_do(tmp_path):
    """A source tree on the path whose kernels were never compiled: the error names the fix."""
    package = tmp_path / "graspopt"
    (package / "solver" / "kernels").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "solver" / "__init__.py").write_text("")
    (package / "solver" / "kernels" / "__init__.py").write_text(
        (ROOT / "solver" / "kernels" / "__init__.py").read_text()
    )
    code = "from graspopt.solver.kernels import gjk"
    r = subprocess.run(
        [sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(tmp_path)!r}); {code}"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 1
    assert "compiled kernel 'gjk' is not built: install graspopt with pip" in r.stderr.splitlines()[-1]


def test_every_error_graspopt_raises_on_purpose_is_in_the_one_tree():
    """Every public exception class of the package is a GraspoptError defined in model/errors (a
    warning, a GraspoptWarning there)."""
    import importlib
    import inspect
    import pkgutil

    import graspopt
    from graspopt.solver.model import errors

    found = {}
    for info in pkgutil.walk_packages(graspopt.__path__, "graspopt."):
        if info.name.endswith("__main__"):  # runs the CLI
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if inspect.isclass(obj) and issubclass(obj, Exception) and obj.__module__.startswith("graspopt"):
                if not name.startswith("_"):
                    found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    kind = {k: errors.GraspoptWarning if issubclass(v, Warning) else errors.GraspoptError for k, v in found.items()}
    outside = sorted(k for k, v in found.items() if v.__module__ != errors.__name__ or not issubclass(v, kind[k]))
    assert outside == []
    assert len(found) >= 9  # the walk saw the tree


def test_no_module_of_the_package_imports_itself_back():
    """No import cycle among graspopt's modules, lazy and TYPE_CHECKING imports counted (grimp
    reads every import statement); the layers contracts in pyproject say which way they go."""
    import grimp

    graph = grimp.build_graph("graspopt")
    cycles = []
    for module in sorted(graph.modules):
        for imported in graph.find_modules_directly_imported_by(module):
            if imported == module or imported.startswith(module + ".") or module.startswith(imported + "."):
                continue  # a package and its own modules (graspopt.solver's lazy names)
            back = graph.find_shortest_chain(importer=imported, imported=module)
            if back:
                cycles.append(" -> ".join([module, *back]))
    assert cycles == []


def test_the_suite_draws_the_same_cases_on_every_run():
    """make test's verdict is the same on every run and machine: its hypothesis profile is
    derandomized (each test's cases from a hash of its source), and no test draws afresh."""
    from hypothesis import settings

    assert settings.default.derandomize is True and settings.default.database is None
    drawing_afresh = [
        p.name for p in (ROOT / "tests").glob("test_*.py") if re.search(r"derandomize\s*=\s*False", p.read_text())
    ]
    assert drawing_afresh == []
