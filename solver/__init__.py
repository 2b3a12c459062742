"""graspopt: grasp force optimisation for whole-limb manipulation (Bicchi's method).

Python API: :func:`analyse` and :func:`solve` take a grasp spec (a dict, JSON
text or :class:`GraspSpec`) and return the JSON-ready result of docs/results.md;
:func:`compile` validates and builds a grasp once for many solves (control
loops, load sweeps); :func:`example` gives a shipped spec by name.
"""

from .kinematics.matrices import GraspMatrices, grasp_matrices
from .model.errors import GraspoptError, SolverError, SolverNotFound, SpecError
from .model.examples import example, example_names
from .model.spec import GraspSpec, parse_spec
from .optimisation.handle import CompiledHandle, compile
from .optimisation.solve import solve
from .subspaces.analysis import analyse, analysis_of
from .subspaces.decomposition import Decomposition, decompose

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
    "example",
    "example_names",
    "grasp_matrices",
    "parse_spec",
    "solve",
]
