"""graspopt's numerics: grasp force optimisation for whole-limb manipulation (Bicchi's method).

Python API: :func:`analyse` and :func:`solve` take a grasp spec (a dict, JSON
text or :class:`GraspSpec`) and return the JSON-ready result of docs/results.md;
:func:`evaluate` and :func:`design_preload` those of docs/quality.md and docs/design.md;
:func:`compile` validates and builds a grasp once for many solves (control
loops, load sweeps); :func:`example` gives a shipped spec by name. For a caller that
validates its own input (a service): :func:`strict_json` reads JSON text as the spec's reader
does, :func:`prepare` validates and resolves a spec once (``files=False``: its URDF may not name
a file) for a check before :func:`solve` takes it, and :func:`directions_of` checks an
evaluation's directions.

The names are loaded when first used, so that importing one module of the package (the CLI's
``graspopt example``, a batch worker) does not import all of them.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names __getattr__ loads, for type checkers
    from .design.design import design_preload  # noqa: F401
    from .kinematics.matrices import GraspMatrices, grasp_matrices  # noqa: F401
    from .kinematics.resolve import parse_spec  # noqa: F401
    from .model.errors import GraspoptError, SolverError, SolverNotFound, SpecError  # noqa: F401
    from .model.examples import example, example_names  # noqa: F401
    from .model.jsontext import strict_json  # noqa: F401
    from .model.spec import GraspSpec  # noqa: F401
    from .quality.directions import directions_of  # noqa: F401
    from .quality.evaluate import evaluate  # noqa: F401
    from .results.analyse import analyse  # noqa: F401
    from .results.handle import CompiledHandle, compile  # noqa: F401
    from .results.prepared import Prepared, prepare  # noqa: F401
    from .results.solve import solve  # noqa: F401
    from .subspaces.analysis import analysis_of  # noqa: F401
    from .subspaces.decomposition import Decomposition, decompose  # noqa: F401

#: Each public name and the module that defines it.
_HOMES = {
    "GraspMatrices": ".kinematics.matrices",
    "grasp_matrices": ".kinematics.matrices",
    "GraspoptError": ".model.errors",
    "SolverError": ".model.errors",
    "SolverNotFound": ".model.errors",
    "SpecError": ".model.errors",
    "example": ".model.examples",
    "export": ".embedded.export",
    "example_names": ".model.examples",
    "GraspSpec": ".model.spec",
    "parse_spec": ".kinematics.resolve",
    "CompiledHandle": ".results.handle",
    "compile": ".results.handle",
    "solve": ".results.solve",
    "Prepared": ".results.prepared",
    "prepare": ".results.prepared",
    "strict_json": ".model.jsontext",
    "directions_of": ".quality.directions",
    "analyse": ".results.analyse",
    "evaluate": ".quality.evaluate",
    "design_preload": ".design.design",
    "analysis_of": ".subspaces.analysis",
    "Decomposition": ".subspaces.decomposition",
    "decompose": ".subspaces.decomposition",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(home, __name__), name)
    globals()[name] = value  # looked up once
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
