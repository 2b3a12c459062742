"""The compiled arithmetic of the hot spots (Cython, built when graspopt is installed).

A grasp's matrices are a few dozen rows: a numpy call's wrapper costs as much as its arithmetic
there, and the matrices and the decomposition took some two hundred of them. A kernel takes the
arrays in, does the arithmetic in C with LAPACK called directly (dense.pxi), and hands arrays
back; the Python modules around it say what it computes and hold the results:

* ``matrices``: G, J, K and the tangents (solver/kinematics/matrices.py);
* ``decomposition``: E, P and the maps between them (solver/subspaces/decomposition.py);
* ``readout``: every number of a result from its solution (solver/results/readout.py), which a
  control loop pays on every solve.

tests/ keeps the numpy formulation of the first two and checks that each kernel agrees with
it to round-off on random grasps.

BLAS threads. OpenBLAS wakes its thread pool even at a grasp's size, and on the project's 2-core
machine the threads only contend: a 12×12 SPD inverse took ~7 µs instead of ~2.5, a new
64-contact grasp 170 ms instead of 71, and two batch workers ran at half the rate of one. So
every kernel call that reaches BLAS or LAPACK runs inside :func:`one_blas_thread`, and the
processes graspopt runs itself (the CLI, batch workers and Ray tasks, the service's workers)
call :func:`hold_blas_to_one_thread`, which also covers numpy's own products.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator
from contextlib import AbstractContextManager
from typing import Any


@functools.cache
def _blas() -> tuple[Any, ...]:
    """threadpoolctl's controllers of the process's BLAS libraries, found on first use (when the
    kernels, and with them scipy's BLAS, are loaded)."""
    from threadpoolctl import ThreadpoolController

    return tuple(c for c in ThreadpoolController().lib_controllers if c.user_api == "blas")


@contextlib.contextmanager
def _limited() -> Iterator[None]:
    # each library's own call (~0.5 µs each way); ThreadpoolController.limit costs ~10–25 µs
    libs = _blas()
    before = [lib.get_num_threads() for lib in libs]
    for lib in libs:
        lib.set_num_threads(1)
    try:
        yield
    finally:
        for lib, n in zip(libs, before, strict=True):
            lib.set_num_threads(n)


def one_blas_thread() -> AbstractContextManager[Any]:
    """The process's BLAS libraries held to one thread for the duration (~4 µs), then set back:
    graspopt leaves no lasting change to them (nothing to do once held for good)."""
    return contextlib.nullcontext() if _held else _limited()


_held = False


def hold_blas_to_one_thread() -> None:
    """Hold the process's BLAS libraries to one thread from now on: for the processes graspopt
    runs itself, not on import (a library must not change its caller's threads for good)."""
    global _held
    if not _held:
        from . import decomposition  # noqa: F401 - loads scipy's BLAS, so that the limit reaches it

        _blas.cache_clear()  # controllers found before that load would miss it
        for lib in _blas():
            lib.set_num_threads(1)
        _held = True
