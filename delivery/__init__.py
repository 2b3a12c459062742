"""graspopt: grasp force optimisation for whole-limb manipulation (Bicchi's method).

The package's layers, from the bottom (pyproject's import-linter contract checks them):

* :mod:`graspopt.solver`: the numerics, which install and import alone (solver/);
* :mod:`graspopt.plots`: pictures of a grasp and the viewer's scene (the ``plots`` extra);
* :mod:`graspopt.service`: the REST service (service/, the ``service`` extra);
* :mod:`graspopt.batch`: JSON Lines batches, local or on Ray (the ``ray`` extra);
* :mod:`graspopt.bench`: the benchmarks' harnesses;
* :mod:`graspopt.cli`: the ``graspopt`` command.

The Python API is :mod:`graspopt.solver`'s: ``from graspopt.solver import solve``.
"""
