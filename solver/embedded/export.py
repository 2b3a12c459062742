"""``export(spec, directory, name)``: a grasp's force program as a self-contained C library, and its
check against ``solve()`` through the system's C compiler and ``ctypes`` (docs/export.md)."""

from __future__ import annotations

import contextlib
import ctypes
import io
import itertools
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import sparse

from ..kinematics.grasp import grasp_of
from ..kinematics.resolve import parse_spec
from ..linalg import Array
from ..model.errors import CliError, SpecError
from ..model.spec import GraspSpec
from . import ccode
from .maps import ExportMaps, export_maps

_BUILDS = itertools.count()
#: How close the export's answer is to the program's optimum, relative to the largest force.
AGREEMENT = 1e-6
#: The compiler flags of the check's builds: ours warning-free; QOCOGEN's sources as it writes them.
OURS = ("-Wall", "-Wextra", "-Werror", "-std=c99")
THEIRS = ("-Wno-unused-parameter", "-Wno-unused-variable")


@dataclass(frozen=True)
class Exported:
    """What ``export`` wrote: the folder, the API's name, and the program's maps."""

    directory: Path
    name: str
    maps: ExportMaps


def _qocogen(maps: ExportMaps, directory: Path) -> None:
    """QOCOGEN's solver of the program into ``directory/qoco`` (the sparsity is the program's own)."""
    try:
        import qocogen
    except ImportError:
        raise CliError("graspopt export needs the export extra: pip install 'graspopt[export]'") from None
    n = maps.G.shape[1]
    # its upper triangle, as QOCO reads P (qocogen's interface passes the matrix it is given on)
    P = None if maps.P is None else sparse.csc_matrix(np.triu(maps.P))
    G = sparse.csc_matrix(maps.G)
    with contextlib.redirect_stdout(io.StringIO()):  # it prints its progress: not our output
        qocogen.generate_solver(
            n, G.shape[0], 0, P, maps.c0, None, None, G, maps.h0, maps.nonneg, len(maps.socs), list(maps.socs),
            output_dir=str(directory), name="qoco",
        )  # fmt: skip
    (directory / "qoco" / "runtest.c").unlink(missing_ok=True)  # its demo; the export has its bench
    (directory / "qoco" / "CMakeLists.txt").unlink(missing_ok=True)  # the export's builds it


def export(spec: GraspSpec | dict[str, Any] | str, directory: str | Path, name: str = "grasp") -> Exported:
    """Write the C library of ``spec``'s grasp into ``directory`` (created; docs/export.md).

    Raises
    ------
    SpecError
        The spec is malformed, or its program cannot be exported (naming the field: another
        backend than Clarabel, redundant joints under displacement bounds).
    """
    if not ccode.NAME.match(name):
        raise SpecError([("name", f"must be a C identifier (letters, digits, _; not first a digit), got {name!r}")])
    s = parse_spec(spec)
    maps = export_maps(s)
    _bounded(s)
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    _qocogen(maps, out)
    loads = np.array([s.wrench() + np.array([0.1 * np.sin(k), 0.1 * np.cos(k), 0.05 * k, 0, 0, 0]) for k in range(8)])
    ccode.write(out, name, s.name, maps, loads)
    return Exported(out, name, maps)


def _compiler() -> str:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise CliError("the check needs a C compiler: apt-get install gcc")
    return cc


def compile_library(exported: Exported, sanitize: bool = False) -> Path:
    """Build the exported library as a shared object with the system's compiler (``-Wall -Wextra
    -Werror`` on the export's own source), into ``directory/build-check``."""
    d, name = exported.directory, exported.name
    build = d / "build-check"
    build.mkdir(exist_ok=True)
    cc = _compiler()
    extra = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g"] if sanitize else ["-O2"]
    objects = []
    for src, flags in [(d / f"{name}.c", OURS)] + [(d / "qoco" / s, THEIRS) for s in ccode.QOCO_SOURCES]:
        obj = build / (src.stem + ".o")
        _run([cc, "-c", "-fPIC", *extra, *flags, f"-I{d}", str(src), "-o", str(obj)])
        objects.append(str(obj))
    # a path of its own per build: the loader keeps a library by its path, and a process may check many
    lib = build / f"lib{name}-{next(_BUILDS)}{'-asan' if sanitize else ''}.so"
    _run([cc, "-shared", *extra, *objects, "-lm", "-o", str(lib)])
    return lib


def compile_bench(exported: Exported, sanitize: bool = False) -> Path:
    """Build ``NAME_bench`` (statically linked with the library's sources)."""
    d, name = exported.directory, exported.name
    cc = _compiler()
    extra = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g"] if sanitize else ["-O3", "-march=native"]
    exe = d / "build-check" / f"{name}_bench{'-asan' if sanitize else ''}"
    exe.parent.mkdir(exist_ok=True)
    sources = [str(d / f"{name}_bench.c"), str(d / f"{name}.c")]
    _run([cc, *extra, *OURS, f"-I{d}", *sources, *(str(d / "qoco" / s) for s in ccode.QOCO_SOURCES),
          *THEIRS, "-lm", "-o", str(exe)])  # fmt: skip
    return exe


def _run(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0 or "warning" in done.stderr:
        raise CliError(f"building the export failed: {' '.join(command[:3])} …: {done.stderr.strip()[:400]}")


def _bounded(spec: GraspSpec) -> None:
    """Refuse a program whose optimum is unbounded at the spec's load: QOCO cannot tell that from
    a failure, so the export would answer "infeasible" where solve() says "unbounded"."""
    from ..results.solve import solve

    if solve(spec)["status"] == "unbounded":
        raise SpecError(
            [("limits", "cannot be exported: the objective is unbounded (bound limits.normal_force or joint_torque)")]
        )


class Library:
    """The built library, called through ``ctypes``: ``solve(load, current_forces)``."""

    def __init__(self, path: Path, exported: Exported):
        l, q = exported.maps.T_w.shape[0], exported.maps.D_y.shape[0]
        fields = [
            ("t", ctypes.c_double * max(l, 1)),
            ("dq", ctypes.c_double * max(q, 1)),
            ("margin", ctypes.c_double),
            ("holds", ctypes.c_int),
            ("status", ctypes.c_int),
            ("iterations", ctypes.c_int),
        ]
        self.Result = type("Result", (ctypes.Structure,), {"_fields_": fields})
        self.lib = ctypes.CDLL(str(path))
        self.fn = getattr(self.lib, f"{exported.name}_solve")
        self.fn.restype = ctypes.c_int
        self.l, self.q = l, q
        self.static_bytes = int(getattr(self.lib, f"{exported.name}_static_bytes")())

    def solve(self, load: Array, current_forces: Array | None = None) -> dict[str, Any]:
        out = self.Result()
        w = (ctypes.c_double * 6)(*np.asarray(load, dtype=float))
        tc = None if current_forces is None else (ctypes.c_double * self.l)(*np.asarray(current_forces, dtype=float))
        self.fn(w, tc, ctypes.byref(out))
        status = {0: "optimal", 1: "infeasible", 2: "inaccurate", 3: "unbalanced"}[out.status]
        return {
            "status": status,
            "t": list(out.t)[: self.l],
            "joint_displacement": list(out.dq)[: self.q],
            "margin": None if np.isnan(out.margin) else out.margin,
            "holds": bool(out.holds),
            "iterations": out.iterations,
        }


def _unique(maps: ExportMaps, e: int) -> bool:
    """Whether the program's optimum has one ``y``: its objective strictly convex in ``y`` (a linear
    objective, max_margin or Σ f_n, has a whole face of optimal forces where few contacts bind)."""
    return maps.P is not None and e > 0 and float(np.linalg.eigvalsh(maps.P[:e, :e]).min()) > 1e-12


def check(spec: GraspSpec | dict[str, Any] | str, exported: Exported, cases: int = 24, seed: int = 0) -> dict[str, Any]:
    """Build the exported library and compare it with ``solve()`` on loads around the spec's, with
    and without measured forces (docs/export.md, the check): status and margin always, and ``t``
    and ``Δq`` where the optimum is unique; elsewhere that the answer balances the load.

    ``agree``: every answer is solve()'s. ``safe``: every answer the library gives is solve()'s,
    but it may have found none (``missed``) where solve() has one, at an edge of the feasible set."""
    from ..results.compiled import compiled_of
    from ..results.solve import Call, solve, solve_compiled

    s = parse_spec(spec)
    g = grasp_of(s)
    compiled = compiled_of(g)
    lib = Library(compile_library(exported), exported)
    maps, rng = exported.maps, np.random.default_rng(seed)
    unique = _unique(maps, maps.E.shape[1])
    # Δq [rad or m] per newton of y: its error compares through the map, as the forces' does
    gain = max(float(np.abs(maps.D_y).sum(axis=1).max(initial=0.0)), 1e-12)
    measured = solve(s)["t"]
    scale_w = np.abs(s.wrench()) + np.array([1.0, 1.0, 1.0, 0.01, 0.01, 0.01])
    worst = {"t": 0.0, "joint_displacement": 0.0, "margin": 0.0, "balance": 0.0}
    failures: list[str] = []  # a wrong answer: a status solve() does not give, or numbers that differ
    missed: list[str] = []  # no answer where solve() has one: QOCO stopped (an edge of the feasible set)
    for k in range(cases):
        factor = 30.0 if k == cases - 1 else 0.3  # the last load far beyond the others
        w = s.wrench() + factor * rng.normal(size=6) * scale_w
        forces = measured if (k % 2 and measured is not None) else None
        call = Call(w, None if forces is None else np.asarray(forces, dtype=float))
        want = solve_compiled(g, compiled, False, time.perf_counter(), call)
        got = lib.solve(w, forces)
        expected = want["status"] if want["status"] in ("optimal", "infeasible", "unbalanced") else "infeasible"
        if got["status"] != expected:
            if want["status"] == "optimal" and got["status"] in ("infeasible", "inaccurate"):
                missed.append(f"load {k}: status {got['status']}, solve() optimal (margin {want['margin']} N)")
            else:
                failures.append(f"load {k}: status {got['status']}, solve() {want['status']}")
            continue
        if want["status"] != "optimal":
            continue
        big = max(1.0, float(np.abs(want["t"]).max()))
        worst["margin"] = max(worst["margin"], abs((got["margin"] or 0.0) - (want["margin"] or 0.0)) / big)
        t = np.asarray(got["t"])
        worst["balance"] = max(worst["balance"], float(np.abs(maps.grasp_matrix @ t + w).max()) / big)
        if unique:  # against the program's optimum solved tight (solve()'s is within its own tolerances)
            _, exact_t, exact_dq = clarabel_answer(maps, w, forces)
            worst["t"] = max(worst["t"], float(np.abs(t - exact_t).max()) / big)
            error = float(np.abs(np.asarray(got["joint_displacement"]) - exact_dq).max(initial=0.0))
            worst["joint_displacement"] = max(worst["joint_displacement"], error / (big * gain))
    safe = not failures and all(v <= AGREEMENT for v in worst.values())
    return {
        "agree": safe and not missed,
        "safe": safe,
        "cases": cases,
        "compared": "status and margin with solve(), t and Δq with the program solved to 1e-13"
        if unique
        else "status and margin with solve(), and that t balances the load (its optimal forces are a set)",
        "largest_relative_error": worst,
        "failures": failures,
        "missed": missed,
        "static_bytes": lib.static_bytes,
    }


#: The check's reference settings, tried in turn until one solves: Clarabel at 1e-13, and where
#: that stops at "almost solved" (paper-4.4 under min_change with a margin, whose equilibrated
#: program it cannot close that far), at 1e-11 without equilibration.
TIGHT = ({"tol": 1e-13, "equilibrate_enable": True}, {"tol": 1e-11, "equilibrate_enable": False})


def clarabel_answer(maps: ExportMaps, w: Array, forces: Any, tight: bool = True) -> tuple[str, Array, Array]:
    """``(status, t, Δq)`` of the exported program for ``(w, forces)`` solved by Clarabel: to 1e-13
    (``tight``; :data:`TIGHT`), the check's reference where the optimum is unique (``solve()`` stops
    at Clarabel's default 1e-8 of the objective, which on a ``min_change`` from measured forces is
    2e-5 of the forces: docs/export.md); with its defaults, what ``solve()`` would give."""
    import clarabel

    tc = np.zeros(maps.T_t.shape[1]) if forces is None else np.asarray(forces, dtype=float)
    h = maps.h0 - maps.H_w @ w - maps.H_t @ tc
    c = maps.c0 + maps.C_w @ w + maps.C_t @ tc
    n = maps.G.shape[1]
    P = sparse.csc_matrix(np.triu(maps.P)) if maps.P is not None else sparse.csc_matrix((n, n))
    cones = ([clarabel.NonnegativeConeT(maps.nonneg)] if maps.nonneg else []) + [
        clarabel.SecondOrderConeT(k) for k in maps.socs
    ]
    for attempt in TIGHT if tight else ({},):
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        if attempt:
            settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = attempt["tol"]
            settings.equilibrate_enable = attempt["equilibrate_enable"]
            settings.max_iter = 400
        sol = clarabel.DefaultSolver(P, c, sparse.csc_matrix(maps.G), h, cones, settings).solve()
        status = str(sol.status).split(".")[-1]
        if status == "Solved":
            break
    y = maps.Y @ np.asarray(sol.x)
    return status, maps.T_w @ w + maps.T_t @ tc + maps.E @ y, maps.D_y @ y + maps.D_t @ tc
