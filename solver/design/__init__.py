"""Preload design (docs/design.md): the one preload that makes a grasp hold across all the
loads it must carry.

:mod:`.loads` reads the loads (wrenches, or the object's weight in several orientations),
:mod:`.preload_program` assembles the one cone program over the preload and every load's active
coordinates, and :mod:`.design` solves it and checks the answer load by load.
"""

from .design import design_preload

__all__ = ["design_preload"]
