"""Grasp quality for planners (docs/quality.md): how much load a grasp carries along each
direction, and how little friction it needs, with the hand's defectivity priced in.

:mod:`.directions` reads the directions a caller asks for, :mod:`.capacity` states and
solves the load-capacity program, :mod:`.friction` bisects on the friction scale, and
:mod:`.evaluate` puts them together as ``evaluate(spec, …)``.
"""

from .evaluate import evaluate

__all__ = ["evaluate"]
