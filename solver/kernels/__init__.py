"""The cold path's compiled arithmetic (Cython, built when graspopt is installed).

A grasp's matrices are a few dozen rows: a numpy call's wrapper costs as much as its arithmetic
there, and a decomposition took ~120 of them. A kernel takes the arrays in, does the arithmetic
in C with LAPACK called directly (dense.pxi), and hands arrays back; the Python modules around it
(solver/subspaces/decomposition.py) say what it computes and hold the results. tests/ keeps each
kernel's numpy formulation and checks the two agree to round-off on random grasps.
"""
