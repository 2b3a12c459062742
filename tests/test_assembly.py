"""Every program graspopt solves, written by the kernel (solver/optimisation/assembly.py) and
made from its labelled rows (solver/optimisation/program.py), against the same programs written
from their statement term by term (tests/reference_program.py): the same rows in the same order
with the same labels, the same cones and objective, on random grasps under every kind of limit,
objective and friction model. The parametric program, with the fiber's columns and the
least-motion rows; the program at the spec's load, over every subspace; its widened form; the
violation program; and the program at a scaled friction."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from graspopt.solver import decompose, grasp_matrices, parse_spec
from graspopt.solver.kinematics.grasp import grasp_of
from graspopt.solver.model.errors import GraspoptError
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.optimisation.assembly import fiber_rows_of, parametric_of, stated
from graspopt.solver.optimisation.cone import ConeProgram, ParametricProgram
from graspopt.solver.optimisation.problem import GraspProblem, Slack, fiber_width
from graspopt.solver.optimisation.program import relaxed, violation_program
from graspopt.solver.optimisation.statement import statement_of
from hypothesis import given, settings
from hypothesis import strategies as st

from tests import reference_program as reference
from tests.strategies import redundant_specs, solve_specs


def _definition(spec, d, subspace: str) -> ParametricProgram:
    """Over y, and the fiber's z where a displacement is bounded and joints are redundant."""
    return reference.parametric_program(statement_of(grasp_of(spec), d, subspace, parametric=True))


def _close(name: str, a: np.ndarray, b: np.ndarray) -> None:
    """Entries to round-off of their scale (the kernel sums its products in its own order)."""
    assert a.shape == b.shape, (name, a.shape, b.shape)
    scale = 1.0 + np.abs(b).max(initial=0.0)
    assert np.allclose(a, b, rtol=0.0, atol=1e-12 * scale), (name, np.abs(a - b).max(initial=0.0))


def _same_program(g: ConeProgram, w: ConeProgram) -> None:
    """Equal programs: shapes, cones (but for empty orthants, where a block has no rows), labels
    and indices exactly; entries and the objective's constant to round-off."""
    cones = [tuple(c for c in p.cones if c[1]) for p in (g, w)]
    assert (cones[0], g.n_y, g.margin_index) == (cones[1], w.n_y, w.margin_index)
    assert (g.row_labels, g.slack_labels) == (w.row_labels, w.slack_labels)
    assert (g.P is None) == (w.P is None)
    assert g.offset == pytest.approx(w.offset, rel=1e-12, abs=1e-12)
    for name, a, b in [("A", g.A, w.A), ("b", g.b, w.b), ("q", g.q, w.q)] + (
        [("P", g.P, w.P)] if g.P is not None else []
    ):
        _close(name, a, b)


def _same(got: ParametricProgram, want: ParametricProgram) -> None:
    _same_program(got.program, want.program)
    for name, a, b in [("A_t", got.A_t, want.A_t), ("P_t", got.P_t, want.P_t), ("q_t", got.q_t, want.q_t)]:
        _close(name, a, b)
    _close("P_tt", got.P_tt, want.P_tt)


def _slack(p: GraspProblem, seed: int) -> Slack:
    """A widening of every limit (and of the required margin) by random amounts."""
    rng = np.random.default_rng(seed)
    k = len(p.contacts)
    boxes = tuple((rng.uniform(0, 1, len(b.lower)), rng.uniform(0, 1, len(b.lower))) for b in p.boxes)
    return Slack(rng.uniform(0, 1, k), rng.uniform(0, 1, k), boxes, float(rng.uniform(0, 1)))


def _at_the_load(s, d, subspace: str) -> None:
    """The program at the spec's load, widened, and its violation program."""
    got, problem = stated(grasp_of(s), d, subspace), statement_of(grasp_of(s), d, subspace)
    assert got.program is not None
    _same_program(got.program, reference.cone_program(problem))
    _same_program(violation_program(got), reference.violation_program(problem))
    slack = _slack(problem, len(problem.t.c))
    wider = relaxed(got, slack)
    assert wider.program is not None
    _same_program(wider.program, reference.cone_program(dataclasses.replace(problem, slack=slack)))


@st.composite
def limited_specs(draw: st.DrawFn) -> dict:
    """A random grasp with exact cones under a random mix of every limit the program has."""
    spec = draw(solve_specs())  # exact cones or pyramids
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
    """The parametric program, and where it moves along the fiber, the least-motion QP's rows
    too; the programs at the spec's load."""
    got = parametric_of(grasp_of(s), d, subspace)
    _same(got, _definition(s, d, subspace))
    _at_the_load(s, d, subspace)
    r = fiber_width(grasp_of(s), d, subspace)
    if r:
        rows, want = (
            fiber_rows_of(got, r),
            reference.fiber_rows(statement_of(grasp_of(s), d, subspace, parametric=True), r),
        )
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


@pytest.mark.parametrize("facets", [4, 8])
@pytest.mark.parametrize("name", ["paper-4.4", "mujoco-parallel-jaw-soft", "allegro-power"])
def test_the_pyramids_are_the_definitions(name, facets):
    """Hard and soft fingers (a soft finger's polytope bounds its torsion both ways)."""
    s = parse_spec(example(name) | {"friction_model": {"kind": "pyramid", "facets": facets}})
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    _check(s, d, "active")


@settings(max_examples=60, deadline=None)
@given(limited_specs())
def test_one_load_of_a_preload_design_is_the_definitions(spec):
    """The designable subspace (E and P both chosen, Δq from E's part), as the design's diagnosis
    states one load, under each of its objectives."""
    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    for objective in [("max_margin", 0.0), ("min_change", 0.3)]:
        got = stated(grasp_of(s), d, "designable", objective)
        problem = dataclasses.replace(
            statement_of(grasp_of(s), d, "designable"), kind=objective[0], margin=objective[1]
        )
        assert got.program is not None
        _same_program(got.program, reference.cone_program(problem))
        _same_program(violation_program(got), reference.violation_program(problem))


@settings(max_examples=60, deadline=None)
@given(limited_specs(), st.sampled_from([0.0, 0.3, 2.0]))
def test_a_scaled_friction_is_the_definitions(spec, kappa):
    """The minimum friction's programs: every μ scaled, a soft finger's μ/γ kept."""
    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    required = ("min_change", s.objective.margin or 0.0)
    problem = statement_of(grasp_of(s), d, parametric=True)
    scaled = tuple(dataclasses.replace(c, friction=kappa * c.friction) for c in problem.contacts)
    want = dataclasses.replace(problem, contacts=scaled, kind="min_change", margin=required[1])
    _same(parametric_of(grasp_of(s), d, "active", required, kappa), reference.parametric_program(want))


def test_the_row_kinds_are_the_ones_a_result_can_name():
    """The kernel's labels (ROW_KINDS) and the result's infeasibility kinds (model/result.py, in
    the OpenAPI document's order) are one list: a limit added to one must be added to the other."""
    from typing import get_args

    from graspopt.solver.kernels.records import ROW_KINDS
    from graspopt.solver.model.result import InfeasibilityEntry

    named = get_args(InfeasibilityEntry.model_fields["kind"].annotation)
    assert sorted(ROW_KINDS) == sorted(k for k in named if k != "equilibrium")
