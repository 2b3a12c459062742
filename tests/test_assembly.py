"""The compiled assembly of the parametric program (solver/optimisation/assembly.py) against its
definition, ``parametric_program(build_problem(…, parametric=True))``: the same rows in the same
order with the same labels, the same cones and objective, and the same fiber columns and
least-motion rows, on random grasps under every kind of limit and objective."""

from __future__ import annotations

import numpy as np
import pytest
from graspopt.solver import decompose, grasp_matrices, parse_spec
from graspopt.solver.model.errors import GraspoptError
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.optimisation.assembly import fiber_rows_of, parametric_of
from graspopt.solver.optimisation.least_motion import fiber_rows
from graspopt.solver.optimisation.problem import build_problem, fiber_width
from graspopt.solver.optimisation.program import ParametricProgram, parametric_program
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import redundant_specs, solve_specs


def _definition(spec, d, subspace: str) -> ParametricProgram:
    """Over y, and the fiber's z where a displacement is bounded and joints are redundant."""
    return parametric_program(build_problem(spec, d, subspace, parametric=True))


def _same(got: ParametricProgram, want: ParametricProgram) -> None:
    """Equal programs: shapes, cones, labels and indices exactly; entries to round-off of their
    scale (the kernel sums its products in its own order)."""
    g, w = got.program, want.program
    assert (g.cones, g.n_y, g.margin_index, g.offset) == (w.cones, w.n_y, w.margin_index, w.offset)
    assert g.row_labels == w.row_labels
    assert (g.P is None) == (w.P is None)
    pairs = [("A", g.A, w.A), ("b", g.b, w.b), ("q", g.q, w.q), ("A_t", got.A_t, want.A_t)]
    pairs += [("P_t", got.P_t, want.P_t), ("q_t", got.q_t, want.q_t), ("P_tt", got.P_tt, want.P_tt)]
    pairs += [("P", g.P, w.P)] if g.P is not None else []
    for name, a, b in pairs:
        assert a.shape == b.shape, (name, a.shape, b.shape)
        scale = 1.0 + np.abs(b).max(initial=0.0)
        assert np.allclose(a, b, rtol=0.0, atol=1e-12 * scale), (name, np.abs(a - b).max(initial=0.0))


@st.composite
def limited_specs(draw: st.DrawFn) -> dict:
    """A random grasp with exact cones under a random mix of every limit the program has."""
    spec = draw(solve_specs())
    spec.pop("friction_model", None)
    q = len(spec["joints"])
    limits = spec["limits"]
    limits["normal_force"] = [draw(st.sampled_from([0.0, 0.5])), draw(st.sampled_from([None, 20.0]))]
    # one number, one per joint, or keyed by name (the joints left out unbounded: no rows)
    if q and draw(st.booleans()):
        limits["joint_torque"] = draw(st.sampled_from([3.0, [float(1 + j) for j in range(q)], {"j0": 2.0}]))
    if q and draw(st.booleans()):
        limits["joint_displacement"] = draw(st.sampled_from([0.05, [0.01 * (1 + j) for j in range(q)], {"j0": 0.02}]))
    if draw(st.booleans()):
        limits["object_displacement"] = {
            "translation": draw(st.sampled_from([None, 0.002])),
            "rotation": draw(st.sampled_from([None, 0.05])),
        }
    if spec["objective"]["kind"] == "max_margin" and draw(st.booleans()):
        spec["objective"]["margin"] = 0.25  # stated, and unused while the margin is maximised
    return spec


@settings(max_examples=150, deadline=None)
@given(limited_specs(), st.sampled_from(["active", "internal"]))
def test_the_kernel_writes_the_program_the_definition_states(spec, subspace):
    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    _check(s, d, subspace)


def _examples() -> list[str]:
    out = []
    for name in example_names():
        try:
            parse_spec(example(name))
        except GraspoptError:
            continue  # an example of a bad spec
        out.append(name)
    return out


def _check(s, d, subspace: str) -> None:
    """The program, and where it moves along the fiber, the least-motion QP's rows too."""
    got = parametric_of(s, d, subspace)
    _same(got, _definition(s, d, subspace))
    r = fiber_width(s, d, subspace)
    if r:
        rows, want = fiber_rows_of(got, r), fiber_rows(build_problem(s, d, subspace, parametric=True), r)
        assert rows.free == want.free
        for a, b in ((rows.F_x, want.F_x), (rows.F_z, want.F_z), (rows.h, want.h)):
            assert a.shape == b.shape
            assert np.allclose(a, b, rtol=0.0, atol=1e-12 * (1.0 + np.abs(b).max(initial=0.0)))


@st.composite
def redundant_limited_specs(draw: st.DrawFn) -> dict:
    """A wrist that carries the object (r ≥ 1) under displacement bounds: the fiber's columns."""
    spec = draw(redundant_specs())
    limits = spec["limits"]
    if draw(st.booleans()):
        limits["joint_displacement"] = draw(st.sampled_from([0.02, {"w0": 0.01}]))
    if draw(st.booleans()) or "joint_displacement" not in limits:
        limits["object_displacement"] = {
            "translation": draw(st.sampled_from([None, 0.002])),
            "rotation": draw(st.sampled_from([None, 0.05])),
        }
    if draw(st.booleans()):
        limits["joint_torque"] = 3.0
    return spec


@settings(max_examples=60, deadline=None)
@given(redundant_limited_specs())
def test_the_fibers_columns_are_the_definitions(spec):
    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    _check(s, d, "active")


@pytest.mark.parametrize("name", _examples())
@pytest.mark.parametrize("subspace", ["active", "internal"])
def test_every_shipped_example_gets_the_definitions_program(name, subspace):
    """Among them the URDF hands, whose position limits are enforced (a box of its own)."""
    s = parse_spec(example(name))
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    _check(s, d, subspace)


def test_the_pyramids_are_the_definitions_own():
    s = parse_spec(example("paper-4.4") | {"friction_model": {"kind": "pyramid", "facets": 8}})
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    _same(parametric_of(s, d), _definition(s, d, "active"))
