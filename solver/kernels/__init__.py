"""The compiled arithmetic of the hot spots (Cython, built when graspopt is installed).

A grasp's matrices are a few dozen rows: a numpy call's wrapper costs as much as its arithmetic
there, and the matrices and the decomposition took some two hundred of them. A kernel takes the
arrays in, does the arithmetic in C with LAPACK called directly (dense.pxi), and hands arrays
back; the Python modules around it say what it computes and hold the results:

* ``gjk``: G, J, K and the tangents (solver/kinematics/matrices.py);
* ``bases``: the subspaces' bases, E, P and the maps between them (solver/subspaces/decomposition.py);
* ``parametric``: the parametric cone program with exact cones, each row labelled with its limit
  (solver/optimisation/assembly.py), which a new geometry pays once;
* ``reader``: the read-out's maps, and every number of a result from its solution
  (solver/results/readout.py), which a control loop pays on every solve.

tests/ keeps the numpy formulation of the first two and checks that each kernel agrees with
it to round-off on random grasps; the program's is written from its statement
(tests/reference_program.py).

BLAS threads. OpenBLAS wakes its thread pool even at a grasp's size, and on a busy machine the
threads only contend: a new grasp's decomposition slows down, and two batch workers ran at half
the rate of one (the bench's batch line shows it). The kernels avoid OpenBLAS's
own threaded routines where a grasp is small (the SPD inverse is unblocked), and the processes
graspopt runs itself (the CLI, batch workers and Ray tasks, the service and its workers) call
:func:`hold_blas_to_one_thread` when they start. A library does not change its caller's
threads: docs/scale.md tells a planner's own process how to do the same.
"""

from __future__ import annotations

from importlib import import_module

#: The compiled modules (one .pyx each).
KERNELS = ("bases", "gjk", "parametric", "reader")

_held = False


def __getattr__(name: str) -> object:
    # ``from graspopt.solver.kernels import <name>`` asks here before it imports the module: import it
    # here, so that a kernel never built gets a message that says what to do, not Python's own
    if name not in KERNELS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    try:
        return import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
        raise ImportError(
            f"graspopt's compiled kernel {name!r} is not built: install graspopt with pip (it compiles "
            "solver/kernels/*.pyx, a C compiler is needed), e.g. `make venv` in a clone"
        ) from None


def hold_blas_to_one_thread() -> None:
    """Hold the process's BLAS libraries to one thread from now on (threadpoolctl), once.

    For a process at its start, before other threads call BLAS: OpenBLAS's thread count is not
    safe to change while another thread is inside it, so graspopt sets it once and never toggles.
    """
    global _held
    if not _held:
        from threadpoolctl import threadpool_limits

        from . import bases  # noqa: F401 - loads scipy's BLAS, so that the limit reaches it

        threadpool_limits(limits=1, user_api="blas")
        _held = True
