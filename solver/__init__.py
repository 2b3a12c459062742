"""graspopt: grasp force optimisation for whole-limb manipulation (Bicchi's method).

Python API: :func:`analyse` and :func:`solve` take a grasp spec (a dict, JSON
text or :class:`GraspSpec`) and return the JSON-ready result of docs/results.md.
"""

from .analysis import analyse, analysis_of
from .decomposition import Decomposition, decompose
from .errors import GraspoptError, SolverError, SolverNotFound, SpecError
from .matrices import GraspMatrices, grasp_matrices
from .solve import solve
from .spec import GraspSpec, parse_spec

__all__ = [
    "Decomposition",
    "GraspMatrices",
    "GraspSpec",
    "GraspoptError",
    "SolverError",
    "SolverNotFound",
    "SpecError",
    "analyse",
    "analysis_of",
    "decompose",
    "grasp_matrices",
    "parse_spec",
    "solve",
]
