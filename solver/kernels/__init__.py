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
"""
