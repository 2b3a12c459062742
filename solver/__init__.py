"""graspopt: grasp force optimisation for whole-limb manipulation (Bicchi's method).

Python API: :func:`analyse` and :func:`solve` take a grasp spec (a dict, JSON
text or :class:`GraspSpec`) and return the JSON-ready result of docs/results.md;
:func:`compile` validates and builds a grasp once for many solves (control
loops, load sweeps).
"""

from .analysis import analyse, analysis_of
from .decomposition import Decomposition, decompose
from .errors import GraspoptError, SolverError, SolverNotFound, SpecError
from .handle import CompiledHandle, compile
from .matrices import GraspMatrices, grasp_matrices
from .solve import solve
from .spec import GraspSpec, parse_spec

__all__ = [
    "CompiledHandle",
    "Decomposition",
    "GraspMatrices",
    "GraspSpec",
    "GraspoptError",
    "SolverError",
    "SolverNotFound",
    "SpecError",
    "analyse",
    "analysis_of",
    "compile",
    "decompose",
    "grasp_matrices",
    "parse_spec",
    "solve",
]
