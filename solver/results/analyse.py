"""``analyse``: the subspaces of a grasp spec, as the ``analysis`` block (docs/results.md)."""

from __future__ import annotations

from typing import Any

from ..kinematics.grasp import grasp_of
from ..kinematics.resolve import parse_spec
from ..model.errors import numerical_failures
from ..model.spec import GraspSpec
from ..subspaces.analysis import analysis_of, decomposition_of


def analyse(spec: GraspSpec | dict[str, Any] | str | bytes) -> dict[str, Any]:
    """Analyse a grasp: ``l, q, rank_G, h, e, p, E, P`` and more (see docs/results.md).

    Raises
    ------
    SpecError
        When the spec is malformed, naming the field.
    """
    g = grasp_of(parse_spec(spec))
    with numerical_failures():
        return analysis_of(decomposition_of(g), g)
