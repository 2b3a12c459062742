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
from contextlib import AbstractContextManager
from typing import Any


@functools.cache
def _controller() -> Any:
    # made on first use, when the kernels (and with them scipy's BLAS) are loaded
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def one_blas_thread() -> AbstractContextManager[Any]:
    """The process's BLAS libraries held to one thread for the duration (threadpoolctl; ~10 µs),
    then set back: graspopt leaves no lasting change to them (nothing to do once held for good)."""
    if _held:
        return contextlib.nullcontext()
    return _controller().limit(limits=1, user_api="blas")


_held = False


def hold_blas_to_one_thread() -> None:
    """Hold the process's BLAS libraries to one thread from now on: for the processes graspopt
    runs itself, not on import (a library must not change its caller's threads for good)."""
    global _held
    if not _held:
        from . import decomposition  # noqa: F401 - loads scipy's BLAS, so that the limit reaches it

        _controller.cache_clear()  # a controller made before that load would not know it
        _controller().limit(limits=1, user_api="blas")
        _held = True
