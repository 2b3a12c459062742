"""The C library of an exported grasp: QOCOGEN's solver of its program, and the thin API around it
that maps the load to the program's data and reads the forces and ``Δq`` out (docs/export.md)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..linalg import Array
from ..model.spec import CONTACT_MODELS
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
    up = name.upper()
    l, q = maps.T_w.shape[0], maps.D_y.shape[0]
    contacts = []
    start = 0
    for cname, model in zip(maps.contact_names, maps.models, strict=True):
        size = CONTACT_MODELS[model].size
        parts = {1: "f_n", 3: "fx fy fz", 4: "fx fy fz m_n", 6: "fx fy fz mx my mz"}[size]
        contacts.append(f" *   t[{start}..{start + size - 1}]  {cname} ({model}): {parts}")
        start += size
    joints = [f" *   dq[{i}]  {j}" for i, j in enumerate(maps.joint_names)]
    return f"""/* {name}.h: the force program of grasp "{spec_name}", exported by graspopt (docs/export.md).
 *
 * One call, no heap: {name}_solve() maps the load (and the measured forces) to the program's data,
 * solves it with the generated QOCO solver in static memory, and reads the contact forces and the
 * joints' set-point changes out. Not re-entrant: one call at a time (the solver's workspace is static).
 *
 * Units and frames: SI, the frame of the spec's positions (the world / base frame).
 *   load[6]           the external wrench on the object: force [N], then moment [N·m] about the
 *                     spec's reference point.
 *   current_forces    NULL, or the measured t ({l} numbers, the order below) [N, N·m]: its preload is held
 *                     and dq moves from its state.
 *   t[{l}]            the contact forces on the object, world frame [N, N·m], contact by contact:
{chr(10).join(contacts)}
 *   dq[{q}]           the change of the joints' set-points [rad, or m for a prismatic joint]:
{chr(10).join(joints) if joints else " *   (none)"}
 *   margin            the grasp's friction margin [N]: the smallest of the contacts' (NaN: none has one)
 */
#ifndef {up}_H
#define {up}_H

#define {up}_L {l}
#define {up}_Q {q}

enum {name}_status {{
  {up}_OPTIMAL = 0,     /* solved: t, dq and margin are the answer */
  {up}_INFEASIBLE = 1,  /* no solution found (the limits cannot hold, or the solver stopped): outputs zeroed */
  {up}_INACCURATE = 2,  /* solved to the solver's reduced accuracy, the limits held to 1e-6 of the
                          data: outputs given, check them */
  {up}_UNBALANCED = 3   /* the load has a part no contact force can resist: outputs zeroed */
}};

typedef struct {{
  double t[{up}_L > 0 ? {up}_L : 1];
  double dq[{up}_Q > 0 ? {up}_Q : 1];
  double margin;
  int holds;       /* 1: optimal and every margin >= -1e-7 N */
  int status;      /* enum {name}_status */
  int iterations;  /* the solver's */
}} {name}_result;

#ifdef __cplusplus
extern "C" {{
#endif
int {name}_solve(const double load[6], const double *current_forces, {name}_result *out);
unsigned long {name}_static_bytes(void);  /* the solver's workspace and the baked data [bytes] */
#ifdef __cplusplus
}}
#endif

#endif
"""


def source(maps: ExportMaps, name: str) -> str:
    """``NAME.c``: the baked matrices and the call."""
    up = name.upper()
    m, n = maps.G.shape
    l, e = maps.E.shape
    q = maps.D_y.shape[0]
    k = len(maps.models)
    sizes = [CONTACT_MODELS[model].size for model in maps.models]
    bonded = [int(CONTACT_MODELS[model].bonded) for model in maps.models]
    moves_c = bool(np.any(maps.C_w) or np.any(maps.C_t))
    arrays = "\n".join(
        [
            _array("H0", maps.h0),
            _array("HW", maps.H_w),
            _array("HT", maps.H_t),
            _array("F0", maps.fixed_h0),
            _array("FW", maps.fixed_H_w),
            _array("FT", maps.fixed_H_t),
            _array("C0", maps.c0),
            _array("CW", maps.C_w),
            _array("CT", maps.C_t),
            _array("TW", maps.T_w),
            _array("TT", maps.T_t),
            _array("EB", maps.E),
            _array("DY", maps.D_y),
            _array("DT", maps.D_t),
            _array("NORMALS", maps.normals),
            _array("MU", maps.friction),
            _array("GAIN", maps.torsion),
            _array("RANGE_G", maps.range_G),
            _array("WRENCH_SCALE", maps.wrench_scale),
            _ints("SIZES", sizes),
            _ints("BONDED", bonded),
            _ints("SOCS", list(maps.socs)),
        ]
    )
    return f"""/* {name}.c: generated by graspopt export (docs/export.md). */
#include <math.h>
#include <string.h>

#include "{name}.h"
/* QOCOGEN's header defines a status table its includers need not use */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-variable"
#include "qoco/qoco_custom.h"
#pragma GCC diagnostic pop

#define M_ROWS {m}
#define N_VARS {n}
#define N_Y {e}
#define N_CONTACTS {k}
#define N_FIXED {len(maps.fixed_h0)}
#define RANK_G {maps.range_G.shape[1]}
#define RANK_TOLERANCE {maps.tolerance!r}
/* the solver's tolerances, tightest first: a program that stops short of one (a load near the
   edge, an optimum inside every limit) is solved again at the next; the last is QOCO's default */
static const double TOLERANCES[] = {{{", ".join(map(repr, TOLERANCES["linear" if maps.P is None else "quadratic"]))}}};
#define ATTEMPTS ((int)(sizeof(TOLERANCES) / sizeof(TOLERANCES[0])))
#define RESIDUAL 1e-6
#define NONNEG {maps.nonneg}
#define N_SOCS {len(maps.socs)}

{arrays}

static Workspace work;
static int loaded = 0;
static double h[M_ROWS > 0 ? M_ROWS : 1];
static double c[N_VARS > 0 ? N_VARS : 1];

/* y = A x + B w + C tc over the given sizes (row-major A, B, C; C skipped without tc) */
static void affine(double *y, int rows, const double *a, const double *x, int nx, const double *b,
                   const double *w, const double *cm, const double *tc, double sign) {{
  for (int i = 0; i < rows; ++i) {{
    double acc = 0.0;
    if (a) for (int j = 0; j < nx; ++j) acc += a[i * nx + j] * x[j];
    for (int j = 0; j < 6 && b; ++j) acc += b[i * 6 + j] * w[j];
    if (tc) for (int j = 0; j < {l}; ++j) acc += cm[i * {l} + j] * tc[j];
    y[i] = (a ? 0.0 : y[i]) + sign * acc;
  }}
}}

static double contact_margin(const double *block, int size, int i) {{
  if (size == 1) return block[0];
  const double *n = &NORMALS[3 * i];
  double fn = block[0] * n[0] + block[1] * n[1] + block[2] * n[2];
  double tx = block[0] - fn * n[0], ty = block[1] - fn * n[1], tz = block[2] - fn * n[2];
  double mn = size == 4 ? GAIN[i] * block[3] : 0.0;
  return MU[i] * fn - sqrt(tx * tx + ty * ty + tz * tz + mn * mn);
}}

/* whether the load has a part outside R(G), as solve() decides it (in scaled wrench coordinates) */
static int unbalanced(const double load[6]) {{
  if (RANK_G == 6) return 0; /* the contacts resist every wrench */
  double ws[6], res[6], norm = 0.0, off = 0.0;
  for (int i = 0; i < 6; ++i) {{ ws[i] = load[i] / WRENCH_SCALE[i]; res[i] = ws[i]; norm += ws[i] * ws[i]; }}
  for (int j = 0; j < RANK_G; ++j) {{
    double along = 0.0;
    for (int i = 0; i < 6; ++i) along += RANGE_G[i * RANK_G + j] * ws[i];
    for (int i = 0; i < 6; ++i) res[i] -= RANGE_G[i * RANK_G + j] * along;
  }}
  for (int i = 0; i < 6; ++i) off += res[i] * res[i];
  return off > RANK_TOLERANCE * RANK_TOLERANCE * (norm > 1e-300 ? norm : 1e-300);
}}

/* whether h lies in the cones, as solve() decides a program with no variables (absolute 1e-9) */
static int within_cones(void) {{
  for (int i = 0; i < NONNEG; ++i)
    if (h[i] < -1e-9) return 0;
  for (int j = 0, start = NONNEG; j < N_SOCS; start += SOCS[j], ++j) {{
    double norm2 = 0.0;
    for (int i = 1; i < SOCS[j]; ++i) norm2 += h[start + i] * h[start + i];
    if (sqrt(norm2) > h[start] + 1e-9) return 0;
  }}
  return 1;
}}

/* whether QOCO's answer meets the limits to RESIDUAL of the data. QOCO has no certificate of
   infeasibility and judges its accuracy against its iterate's own size: on a program with no
   solution the iterate can grow until a point far from feasible passes, "solved" at 1e-10 with a
   primal residual of 103 N and an objective of 3e12 on a random grasp under a far load */
static int feasible(void) {{
  double largest = 0.0;
  for (int i = 0; i < M_ROWS; ++i) largest = fabs(h[i]) > largest ? fabs(h[i]) : largest;
  return work.sol.pres <= RESIDUAL * (1.0 + largest);
}}

/* the program's status at this call's h and c; QOCO's solution in work.sol where it has one */
static int solved(void) {{
  if (N_VARS == 0) return within_cones() ? {up}_OPTIMAL : {up}_INFEASIBLE; /* nothing to choose */
  update_h(&work, h);
  if ({int(moves_c)}) update_c(&work, c);
  for (int attempt = 0; attempt < ATTEMPTS; ++attempt) {{
    work.settings.abstol = work.settings.reltol = TOLERANCES[attempt];
    qoco_custom_solve(&work);
    if (work.sol.status == QOCO_CUSTOM_SOLVED) return feasible() ? {up}_OPTIMAL : {up}_INFEASIBLE;
  }}
  if (work.sol.status == QOCO_CUSTOM_SOLVED_INACCURATE && feasible()) return {up}_INACCURATE;
  return {up}_INFEASIBLE;
}}

int {name}_solve(const double load[6], const double *current_forces, {name}_result *out) {{
  if (unbalanced(load)) {{
    memset(out, 0, sizeof(*out));
    out->margin = NAN;
    out->status = {up}_UNBALANCED;
    return out->status;
  }}
  /* the limits no force changes (a normal force's bound under the preload alone) */
  for (int i = 0; i < N_FIXED; ++i) {{
    double value = F0[i];
    for (int j = 0; j < 6; ++j) value -= FW[i * 6 + j] * load[j];
    if (current_forces) for (int j = 0; j < {l}; ++j) value -= FT[i * {l} + j] * current_forces[j];
    if (value < -1e-9 * (1.0 + fabs(F0[i]))) {{
      memset(out, 0, sizeof(*out));
      out->margin = NAN;
      out->status = {up}_INFEASIBLE;
      return out->status;
    }}
  }}
  if (!loaded) {{
    set_default_settings(&work);
    /* no iterative refinement: a second product and pair of triangular solves per step that the
       check's agreement does not need (export --check) */
    work.settings.iter_ref_iters = 0;
    load_data(&work);
    loaded = 1;
  }}
  for (int i = 0; i < M_ROWS; ++i) h[i] = H0[i];
  affine(h, M_ROWS, NULL, NULL, 0, HW, load, HT, current_forces, -1.0);
  if ({int(moves_c)}) {{
    for (int i = 0; i < N_VARS; ++i) c[i] = C0[i];
    affine(c, N_VARS, NULL, NULL, 0, CW, load, CT, current_forces, 1.0);
  }}
  int status = solved();
  memset(out, 0, sizeof(*out));
  out->iterations = N_VARS ? work.sol.iters : 0;
  out->margin = NAN;
  out->status = status;
  if (status == {up}_INFEASIBLE) return status;
  const double *y = work.sol.x; /* the program's first variables are y */
  affine(out->t, {l}, EB, y, N_Y, TW, load, TT, current_forces, 1.0);
  if ({q}) affine(out->dq, {q}, DY, y, N_Y, NULL, load, DT, current_forces, 1.0);
  int start = 0;
  for (int i = 0; i < N_CONTACTS; ++i) {{
    if (!BONDED[i]) {{
      double g = contact_margin(&out->t[start], SIZES[i], i);
      if (isnan(out->margin) || g < out->margin) out->margin = g;
    }}
    start += SIZES[i];
  }}
  out->holds = out->status == {up}_OPTIMAL && (isnan(out->margin) || out->margin >= -1e-7);
  return out->status;
}}

unsigned long {name}_static_bytes(void) {{
  return (unsigned long)(sizeof(work) + sizeof(h) + sizeof(c) + sizeof(H0) + sizeof(HW) + sizeof(HT)
                         + sizeof(F0) + sizeof(FW) + sizeof(FT)
                         + sizeof(C0) + sizeof(CW) + sizeof(CT) + sizeof(TW) + sizeof(TT) + sizeof(EB)
                         + sizeof(DY) + sizeof(DT) + sizeof(NORMALS) + sizeof(MU) + sizeof(GAIN)
                         + sizeof(SIZES) + sizeof(BONDED) + sizeof(SOCS));
}}
"""


def bench(name: str, loads: Array) -> str:
    """``NAME_bench.c``: the median time of 10,000 solves over the given loads, timed in C."""
    rows = ",\n  ".join("{" + ", ".join(repr(float(x)) for x in w) + "}" for w in loads)
    return f"""/* {name}_bench.c: the median of 10,000 {name}_solve() calls, timed in C (graspopt export). */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "{name}.h"

static const double LOADS[][6] = {{
  {rows}
}};
#define N_LOADS ((int)(sizeof(LOADS) / sizeof(LOADS[0])))

static int by_value(const void *a, const void *b) {{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}}

int main(int argc, char **argv) {{
  int runs = argc > 1 ? atoi(argv[1]) : 10000;
  if (runs < 1) runs = 1;
  double *times = malloc(sizeof(double) * (size_t)runs);
  if (!times) return 1;
  {name}_result r;
  for (int k = 0; k < 100; ++k) {name}_solve(LOADS[k % N_LOADS], NULL, &r);
  for (int k = 0; k < runs; ++k) {{
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    {name}_solve(LOADS[k % N_LOADS], NULL, &r);
    clock_gettime(CLOCK_MONOTONIC, &b);
    times[k] = (double)(b.tv_sec - a.tv_sec) + (double)(b.tv_nsec - a.tv_nsec) * 1e-9;
  }}
  qsort(times, (size_t)runs, sizeof(double), by_value);
  printf("{{\\"median_s\\": %.9g, \\"best_s\\": %.9g, \\"runs\\": %d, \\"static_bytes\\": %lu, \\"status\\": %d}}\\n",
         times[runs / 2], times[0], runs, {name}_static_bytes(), r.status);
  free(times);
  return 0;
}}
"""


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
