"""Remembered validation (solver.model.incremental): a hit is the spec a full validation gives, or the same error."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest
from graspopt.solver import cache, example, solve
from graspopt.solver.kinematics.resolve import parse_spec, resolved
from graspopt.solver.model import incremental
from graspopt.solver.model.errors import SpecError
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .strategies import grasp_specs
from .urdfs import chain, on_robot


def _error(data: dict[str, Any]) -> list[tuple[str, str]] | None:
    try:
        parse_spec(data)
    except SpecError as exc:
        return exc.errors
    return None


def _hit(data: dict[str, Any]) -> tuple[Any, incremental.Known | None]:
    """Parse ``data`` after a spec with its static part has been remembered (a hit, if any)."""
    base = {k: v for k, v in data.items() if k not in incremental.PER_CALL_FIELDS}
    try:
        incremental.parse(copy.deepcopy(base), resolved)
    except SpecError:  # a bad static part: nothing remembered, the call below says what is wrong
        pass
    return incremental.parse(data, resolved)


per_call = st.fixed_dictionaries(
    {},
    optional={
        "name": st.text(max_size=140),
        "description": st.none() | st.text(max_size=20),
        "load": st.fixed_dictionaries(
            {}, optional={"force": st.lists(st.floats(-20, 20), min_size=3, max_size=3), "moment": st.just([0, 0, 0.1])}
        ),
        "current_forces": st.none() | st.lists(st.floats(-5, 5), min_size=0, max_size=20),
        "solver": st.sampled_from(["clarabel", "cvxpy", "osqp", "nope"]),
    },
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grasp_specs(max_contacts=4, max_joints=4), per_call)
def test_a_hit_is_the_spec_a_full_validation_gives(spec, call):
    cache.shared.clear()
    data = spec | call
    expected = _error(data)
    if expected is not None:  # then the remembered path raises the very same error
        with pytest.raises(SpecError) as exc:
            _hit(data)
        assert exc.value.errors == expected
        return
    got, known = _hit(data)
    assert known is not None and known.spec is not got  # a copy with this call's fields
    assert got == parse_spec(data)
    assert got.model_dump() == parse_spec(data).model_dump()


def test_the_static_part_is_keyed_exactly():
    """Values that pickle tells apart and validation may treat differently are different keys."""
    spec = example("paper-4.1")
    incremental.parse(spec, resolved)
    for path, bad in [("friction", math.nan), ("friction", "0.5"), ("friction", True), ("friction", None)]:
        changed = copy.deepcopy(spec)
        changed["contacts"][0][path] = bad
        with pytest.raises(SpecError) as exc:
            incremental.parse(changed, resolved)
        assert exc.value.errors == _error(changed)
        assert "contacts[0].friction" in exc.value.errors[0][0]


def test_a_changed_spec_is_not_mistaken_for_the_remembered_one():
    spec = example("paper-4.4")
    first = solve(spec)
    moved = copy.deepcopy(spec)
    moved["contacts"][1]["position"][2] += 0.001
    assert solve(moved)["t"] != first["t"]
    spec["contacts"][1]["position"][2] += 0.001  # the caller's own dict, changed in place
    assert solve(spec)["t"] == solve(moved)["t"]


def test_solve_on_a_hit_equals_a_solve_from_the_model():
    spec = example("paper-4.4")
    solve(spec)
    for k in range(3):
        call = spec | {"load": {"force": [0.1 * k, 0.0, -9.81]}, "name": f"n{k}"}
        a, b = solve(call), solve(parse_spec(call))
        for r in (a, b):
            r["solver"].pop("total_time_s")
            r["solver"].pop("solve_time_s")
        assert a == b
        assert a["name"] == f"n{k}"


def test_a_urdf_file_is_read_again_on_every_call(tmp_path):
    """A spec naming a URDF file is validated afresh: the file may change between calls."""
    path = tmp_path / "robot.urdf"
    path.write_text(chain(3, "revolute"))
    spec = on_robot(str(path), link="l3")
    assert parse_spec(spec).q == 3
    assert incremental.parse(spec, resolved)[1] is None
    path.write_text(chain(2, "revolute"))
    with pytest.raises(SpecError, match="l3"):  # the link is gone: seen, not remembered
        incremental.parse(spec, resolved)


def test_entries_count_against_the_cache_budget(tmp_path):
    """A remembered spec counts what it holds, and a not-remembered one (a URDF file's) its slot:
    the budget bounds both, however many distinct specs a batch brings."""
    cache.shared.clear()
    incremental.parse(example("paper-4.4"), resolved)
    assert cache.shared.bytes >= 10_000  # a validated paper-4.4 holds ~13 kB (tracemalloc)
    path = tmp_path / "robot.urdf"
    path.write_text(chain(3, "revolute"))
    before = cache.shared.max_bytes
    try:
        cache.shared.resize(50 * incremental.NOT_KEPT_BYTES)
        for k in range(200):  # distinct static parts: each a new key
            spec = on_robot(str(path), link="l3")
            spec["contacts"][0]["position"][0] += 1e-3 * k
            assert incremental.parse(spec, resolved)[1] is None
        assert 0 < len(cache.shared) <= 50
    finally:
        cache.shared.resize(before)


def test_an_inline_urdf_is_remembered():
    spec = on_robot(chain(3, "revolute"), link="l3")
    assert incremental.parse(spec, resolved)[1] is not None
    got, known = incremental.parse(spec | {"load": {"force": [0, 0, -1]}}, resolved)
    assert known is not None
    assert got.model_dump() == parse_spec(spec | {"load": {"force": [0, 0, -1]}}).model_dump()
    assert got.joint_names == ["j0", "j1", "j2"]  # the kinematics come along


def test_what_pickle_refuses_is_validated_afresh():
    spec = example("paper-4.1")
    spec["reference_point"] = (x for x in [0.0, 0.0, 0.01])  # a generator: pickle refuses it, pydantic reads it
    got, known = incremental.parse(spec, resolved)
    assert known is None
    assert got == parse_spec(spec | {"reference_point": [0.0, 0.0, 0.01]})


def test_prepare_refuses_a_file_for_input_from_elsewhere_and_solves_as_solve():
    """``solver.prepare(data, files=False)`` is a request body's validation: its URDF must be
    inline or shipped. What it prepares, solve answers as it answers the dict, and a geometry
    prepared again is remembered."""
    from graspopt.solver import Prepared, prepare

    robot = example("allegro-fingertip")
    named = {**robot, "robot": {**robot["robot"], "urdf": "/srv/hand.urdf"}}
    with pytest.raises(SpecError) as info:
        prepare(copy.deepcopy(named), files=False)
    assert info.value.errors == [
        ("robot.urdf", "give the URDF text or a shipped robot (graspopt:NAME), not a file path")
    ]
    spec = example("paper-4.4")
    prepared = prepare(copy.deepcopy(spec), files=False)
    assert isinstance(prepared, Prepared) and prepare(prepared) is prepared
    assert _same(solve(prepared), solve(copy.deepcopy(spec)))
    again = prepare({**copy.deepcopy(spec), "load": {"force": [0, 0, -2], "moment": [0, 0, 0]}}, files=False)
    assert again.known is prepared.known is not None  # the static part validated once
    assert tuple(again.spec.load.force) == (0, 0, -2)


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Two results alike but for the times they took."""

    def untimed(r: dict[str, Any]) -> dict[str, Any]:
        return {**r, "solver": {k: v for k, v in r["solver"].items() if not k.endswith("_time_s")}}

    return untimed(a) == untimed(b)


def test_a_remembered_spec_takes_its_grasp_with_its_own_call_data():
    """The numeric grasp a hit takes (the static part's, with the call's fields) is the one a
    fresh spec makes, field by field."""
    import dataclasses

    import numpy as np
    from graspopt.solver.kinematics.grasp import _made, grasp_of

    cache.shared.clear()  # the first call remembers: another test may have solved this geometry
    first = example("paper-4.4")
    spec, known = incremental.parse(first, resolved)
    assert known is not None and grasp_of(spec, known) is known.grasp
    second = first | {"name": "again", "solver": "cvxpy", "load": {"force": [0.1, 0.2, -1.0], "moment": [0, 0, 0.01]}}
    second["current_forces"] = solve(first)["t"]
    taken, fresh = grasp_of(incremental.parse(second, resolved)[0], known), _made(parse_spec(second))
    for f in dataclasses.fields(fresh):
        if not f.name.startswith("_"):  # the matrices and checks are made by functions of equal specs
            a, b = getattr(taken, f.name), getattr(fresh, f.name)
            assert np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b, f.name
    assert taken.name == "again" and taken.solver == "cvxpy" and known.grasp.name != "again"
