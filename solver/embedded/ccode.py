"""The C library of an exported grasp: QOCOGEN's solver of its program, and the thin API around it
that maps the load to the program's data and reads the forces and ``Δq`` out (docs/export.md)."""

from __future__ import annotations

import functools
import re
import string
from importlib import resources
from pathlib import Path

import numpy as np

from ..linalg import Array
from ..model.schema import CONTACT_MODELS
from .maps import ExportMaps

#: The C identifier an export's ``name`` must be (it prefixes every symbol of the API).
NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]{0,40}$")
#: QOCOGEN's own sources, in the folder it writes (``qoco/``).
QOCO_SOURCES = ("qoco_custom.c", "cone.c", "utils.c", "ldl.c", "kkt.c")

#: QOCO's tolerances (absolute and relative), tightest first: a program that stops short of one
#: is solved again at the next, the last QOCO's default. A quadratic objective's optimum is unique
#: and its forces are compared with the exact optimum's, whose distance from an answer goes as the
#: square root of its gap: 1e-10 first. A linear objective's (max_margin, Σ f_n) value is off by
#: the gap itself: 1e-8 first, Clarabel's default, which solve() uses.
TOLERANCES = {"quadratic": (1e-10, 1e-8, 1e-7), "linear": (1e-8, 1e-7)}


@functools.cache
def _template(file: str) -> string.Template:
    """A C file of the export, its ``${...}`` the grasp's numbers and names (templates/)."""
    return string.Template(resources.files(__package__).joinpath("templates", file).read_text(encoding="utf-8"))


def _filled(file: str, **values: object) -> str:
    return _template(file).substitute(values)


def _array(name: str, values: Array, kind: str = "double") -> str:
    flat = np.asarray(values, dtype=float).ravel()
    if flat.size == 0:  # C has no empty arrays: one unused entry
        return f"static const {kind} {name}[1] = {{0}};"
    body = ",\n  ".join(", ".join(repr(float(x)) for x in flat[i : i + 4]) for i in range(0, flat.size, 4))
    return f"static const {kind} {name}[{flat.size}] = {{\n  {body}\n}};"


def _ints(name: str, values: list[int]) -> str:
    if not values:
        return f"static const int {name}[1] = {{0}};"
    return f"static const int {name}[{len(values)}] = {{{', '.join(str(v) for v in values)}}};"


def header(maps: ExportMaps, name: str, spec_name: str) -> str:
    """``NAME.h``: the one header, with the units, the frames and the order of contacts and joints."""
    contacts = []
    start = 0
    for cname, model in zip(maps.contact_names, maps.models, strict=True):
        size = CONTACT_MODELS[model].size
        parts = {1: "f_n", 3: "fx fy fz", 4: "fx fy fz m_n", 6: "fx fy fz mx my mz"}[size]
        contacts.append(f" *   t[{start}..{start + size - 1}]  {cname} ({model}): {parts}")
        start += size
    joints = [f" *   dq[{i}]  {j}" for i, j in enumerate(maps.joint_names)]
    return _filled(
        "api.h", name=name, up=name.upper(), l=maps.T_w.shape[0], q=maps.D_y.shape[0], spec_name=spec_name,
        contacts="\n".join(contacts), joints="\n".join(joints) if joints else " *   (none)",
    )  # fmt: skip


def source(maps: ExportMaps, name: str) -> str:
    """``NAME.c``: the baked matrices and the call."""
    tolerances = TOLERANCES["linear" if maps.P is None else "quadratic"]
    return _filled(
        "api.c", name=name, up=name.upper(), m=maps.G.shape[0], n=maps.G.shape[1], e=maps.E.shape[1],
        k=len(maps.models), l=maps.E.shape[0], q=maps.D_y.shape[0], fixed=len(maps.fixed_h0),
        rank_G=maps.range_G.shape[1], rank_tolerance=repr(maps.tolerance), tolerances=", ".join(map(repr, tolerances)),
        nonneg=maps.nonneg, socs=len(maps.socs), arrays=_arrays(maps),
        moves_c=int(bool(np.any(maps.C_w) or np.any(maps.C_t))),
    )  # fmt: skip


def _arrays(maps: ExportMaps) -> str:
    """The baked data of ``NAME.c``: the program's maps, the contacts' numbers and the cones."""
    sizes = [CONTACT_MODELS[model].size for model in maps.models]
    bonded = [int(CONTACT_MODELS[model].bonded) for model in maps.models]
    doubles = [
        ("H0", maps.h0), ("HW", maps.H_w), ("HT", maps.H_t), ("F0", maps.fixed_h0), ("FW", maps.fixed_H_w),
        ("FT", maps.fixed_H_t), ("C0", maps.c0), ("CW", maps.C_w), ("CT", maps.C_t), ("TW", maps.T_w),
        ("TT", maps.T_t), ("EB", maps.E), ("DY", maps.D_y), ("DT", maps.D_t), ("NORMALS", maps.normals),
        ("MU", maps.friction), ("GAIN", maps.torsion), ("RANGE_G", maps.range_G), ("WRENCH_SCALE", maps.wrench_scale),
    ]  # fmt: skip
    ints = [("SIZES", sizes), ("BONDED", bonded), ("SOCS", list(maps.socs))]
    return "\n".join([*(_array(n, v) for n, v in doubles), *(_ints(n, v) for n, v in ints)])


def bench(name: str, loads: Array) -> str:
    """``NAME_bench.c``: the median time of 10,000 solves over the given loads, timed in C."""
    rows = ",\n  ".join("{" + ", ".join(repr(float(x)) for x in w) + "}" for w in loads)
    return _filled("bench.c", name=name, rows=rows)


def cmake(name: str) -> str:
    qoco = " ".join(f"qoco/{s}" for s in QOCO_SOURCES)
    return f"""# The exported grasp {name} (graspopt export; docs/export.md): a static library and its bench.
cmake_minimum_required(VERSION 3.18)
project({name} C)
set(CMAKE_C_STANDARD 99)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_library({name} STATIC {name}.c {qoco})
target_include_directories({name} PUBLIC ${{CMAKE_CURRENT_SOURCE_DIR}})
target_compile_options({name} PRIVATE -Wall -Wextra)
# QOCOGEN's own sources leave parameters and a status table unused
set_source_files_properties({qoco} PROPERTIES COMPILE_OPTIONS "-Wno-unused-parameter;-Wno-unused-variable")
target_link_libraries({name} PUBLIC m)
add_executable({name}_bench {name}_bench.c)
target_link_libraries({name}_bench {name})
"""


def readme(name: str, spec_name: str, maps: ExportMaps) -> str:
    l, q = maps.T_w.shape[0], maps.D_y.shape[0]
    return f"""# {name}: the exported force program of grasp "{spec_name}"

Generated by `graspopt export` (graspopt's docs/export.md). One header, one call, no heap:

```c
#include "{name}.h"
{name}_result r;
double load[6] = {{0, 0, -9.81, 0, 0, 0}};           /* force [N], moment [N·m] */
if ({name}_solve(load, NULL, &r) == {name.upper()}_OPTIMAL) {{ /* r.t[{l}], r.dq[{q}], r.margin */ }}
```

Build: `cmake -B build && cmake --build build` (a static library `lib{name}.a` and
`{name}_bench`, which prints the median time of 10,000 calls). The header says the units, the
frames and the order of the contacts and joints. Everything but the load and the measured forces
is baked in: export again when the grasp's geometry, contacts, stiffness or limits change.
`qoco/` is QOCOGEN's generated solver (BSD 3-Clause, its LICENSE there).
"""


def write(directory: Path, name: str, spec_name: str, maps: ExportMaps, loads: Array) -> None:
    """Write the API, its bench, the CMakeLists and the README beside QOCOGEN's ``qoco/``."""
    (directory / f"{name}.h").write_text(header(maps, name, spec_name), encoding="utf-8")
    (directory / f"{name}.c").write_text(source(maps, name), encoding="utf-8")
    (directory / f"{name}_bench.c").write_text(bench(name, loads), encoding="utf-8")
    (directory / "CMakeLists.txt").write_text(cmake(name), encoding="utf-8")
    (directory / "README.md").write_text(readme(name, spec_name, maps), encoding="utf-8")
