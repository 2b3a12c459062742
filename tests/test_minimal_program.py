"""The program the solver sees has no row or column that constrains nothing: each shipped
example's compiled program has exactly the rows its limits imply and the columns its variables
need, and every row and column moves with something (#42: the smallest program)."""

from __future__ import annotations

import numpy as np
import pytest
from graspopt.solver import parse_spec
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.results.compiled import compiled_of

CONE = {"frictionless": 1, "hard_finger": 3, "soft_finger": 4, "complete": 0}


def _implied(spec) -> tuple[int, int]:  # type: ignore[no-untyped-def]
    """(rows, columns) of the active program from the spec's limits and objective."""
    g = grasp_of(spec)
    c = compiled_of(g)
    b, models = g.bounds, [x.model for x in spec.contacts]
    facets = g.facets
    rows = 0
    for m in models:
        if m == "complete":
            continue
        cone = CONE[m] if facets is None or m == "frictionless" else facets * (2 if m == "soft_finger" else 1)
        rows += cone + 1  # the margin's, and f_n ≥ f_min
    rows += len(models) * int(np.isfinite(b.normal_force[1]))
    for bound in (b.joint_torque, b.joint_displacement):
        rows += 0 if bound is None else 2 * int(np.isfinite(bound).sum())
    if b.joint_position is not None:
        rows += int(np.isfinite(b.joint_position[0]).sum() + np.isfinite(b.joint_position[1]).sum())
    rows += 6 * ((b.translation is not None) + (b.rotation is not None))
    margin = spec.objective.kind == "max_margin" and any(m != "complete" for m in models)
    return rows, c.decomposition.e + c.fiber_width + int(margin)


@pytest.mark.parametrize("name", example_names(well_formed=True))
def test_each_examples_program_has_the_rows_its_limits_imply_and_none_dead(name):
    spec = parse_spec(example(name))
    p = compiled_of(grasp_of(spec)).clarabel.parametric
    A, A_t = p.program.A, p.A_t
    assert A.shape == _implied(spec), (A.shape, _implied(spec))
    assert (np.abs(A).max(axis=0) > 0).all(), "a variable no row holds"
    assert (np.abs(np.hstack([A, A_t])).max(axis=1) > 0).all(), "a row that moves with nothing"


def test_a_pyramid_has_its_facets_rows_instead_of_the_cones():
    spec = parse_spec(example("paper-4.4") | {"friction_model": {"kind": "pyramid", "facets": 8}})
    assert compiled_of(grasp_of(spec)).clarabel.parametric.program.A.shape == _implied(spec)
