"""The compiled kernels (solver/kernels/): G, J, K against their numpy formulation
(tests/reference_matrices.py) on random grasps and every shipped example of the geometry form,
and each kernel's refusal of shapes that disagree. The decomposition kernel's comparison with
its numpy formulation is in test_decomposition.py; the read-out's with the per-quantity
definitions in test_solve.py."""

from __future__ import annotations

import json

import numpy as np
import pytest
from graspopt.solver import SpecError, grasp_matrices, parse_spec
from graspopt.solver.kernels import gjk as kernel
from graspopt.solver.kernels import reader as readout_kernel
from graspopt.solver.kinematics.matrices import transmits
from graspopt.solver.kinematics.plausibility import AWAY
from graspopt.solver.model.examples import example, example_names
from hypothesis import given, settings
from hypothesis import strategies as st

from tests import reference_matrices as numpy_matrices
from tests.strategies import grasp_specs


def _assert_matches(spec) -> None:
    s = parse_spec(spec)
    got, want = grasp_matrices(s), numpy_matrices.geometry(s)
    for name in ("G", "J", "wrench_map", "tangents"):
        np.testing.assert_allclose(getattr(got, name), want[name], rtol=0, atol=1e-15, err_msg=name)
    for name in ("K", "compliance"):
        expected = want[name]
        np.testing.assert_allclose(
            getattr(got, name), expected, rtol=0, atol=1e-12 * np.abs(expected).max(), err_msg=name
        )
    np.testing.assert_array_equal(got.is_moment, want["is_moment"])
    assert got.length_scale == pytest.approx(want["length_scale"], rel=1e-15)
    # exactly symmetric, both: the decomposition relies on it
    np.testing.assert_array_equal(got.K, got.K.T)
    np.testing.assert_array_equal(got.compliance, got.compliance.T)


@settings(max_examples=300)
@given(grasp_specs())
def test_the_kernel_computes_what_the_numpy_formulation_does(spec):
    _assert_matches(spec)


@pytest.mark.parametrize("name", example_names())
def test_the_kernel_matches_numpy_on_every_shipped_example(name):
    spec = example(name)
    try:
        s = parse_spec(spec)
    except SpecError:
        pytest.skip("an example of a bad spec")
    if s.robot is not None or s.matrices is not None:
        pytest.skip("not the geometry form: its G and J do not come from the joints")
    _assert_matches(spec)


@settings(max_examples=150)
@given(grasp_specs())
def test_the_displacement_map_is_its_numpy_formulation(spec):
    """``Decomposition.displacement_map`` (solver/kernels/reader.pyx ``moves``) against its numpy
    formulation (tests/reference_decomposition.py): the same entries kept and cut, the gains to
    round-off (numpy may sum a long row pairwise)."""
    from graspopt.solver import decompose

    from tests.reference_decomposition import displacement_map

    s = parse_spec(spec)
    d = decompose(grasp_matrices(s), s.rank_tolerance)
    M, g = d.displacement_map
    m = d.matrices
    want_M, want_g = displacement_map(d.active_to_joints, d.active_to_object, m.length_scale, m.prismatic)
    np.testing.assert_array_equal(M, want_M)
    np.testing.assert_allclose(g, want_g, rtol=1e-14, atol=0)


@settings(max_examples=300)
@given(st.integers(1, 12), st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.3, 1.0]))
def test_the_normals_check_is_its_numpy_formulation(k, seed, on_contact):
    """``gjk.facing_away`` against tests/reference_matrices.py on random contacts: normals drawn
    near the threshold's cosine, and (``on_contact``) a contact placed on the reference point or
    on the centroid, where that estimate says nothing."""
    rng = np.random.default_rng(seed)
    positions = rng.normal(size=(k, 3))
    if on_contact:
        positions[0] = 0.0 if on_contact < 1 else positions[1:].mean(axis=0) if k > 1 else 0.0
    reference = np.zeros(3)
    # each normal drawn about the direction to one of the two estimates, so that they disagree
    target = np.where(rng.random((k, 1)) < 0.5, reference, positions.mean(axis=0)) - positions
    towards = target / np.maximum(np.linalg.norm(target, axis=1), 1e-300)[:, None]
    normals = towards * rng.choice([-1.0, -0.1, 0.1, 1.0], size=(k, 1)) + 0.3 * rng.normal(size=(k, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    want = numpy_matrices.facing_away(positions, normals, reference, AWAY)
    assert kernel.facing_away(positions, normals, reference, AWAY) == want


def test_the_normals_check_names_the_flipped_contact():
    """Two jaws, the second's normal flipped: it alone is named, whichever estimate sits beside it."""
    positions = np.array([[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]])
    normals = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert kernel.facing_away(positions, normals, np.zeros(3), AWAY) == [1]
    assert kernel.facing_away(positions, -normals, np.zeros(3), AWAY) == [0]
    assert kernel.facing_away(positions, normals * [[1], [-1]], np.zeros(3), AWAY) == []


def test_a_normal_through_the_reference_point_has_an_exactly_zero_arm():
    """A contact at p: its moments cancel exactly, so no round-off arm can set the length scale."""
    n = np.array([[0.6, 0.8, 0.0]])
    S = kernel.wrench_map(transmits(("frictionless",)), n)
    G = kernel.grasp_matrix(np.array([[0.3, 0.1, -0.2]]), np.array([0.3, 0.1, -0.2]), S)
    assert not G[3:].any()


@pytest.mark.parametrize(
    "call",
    [
        lambda: kernel.wrench_map(transmits(("frictionless", "hard_finger")), np.ones((1, 3))),
        lambda: kernel.wrench_map(
            transmits(("hard_finger",))._replace(moments=np.array([2], dtype=np.intc)), np.ones((1, 3))
        ),
        lambda: kernel.compliance(np.ones(3), np.ones((3, 2)), np.ones(1)),
        lambda: kernel.inverse_spd(np.ones((2, 3))),
        lambda: readout_kernel.moves(np.ones((2, 3)), np.ones((6, 2)), 1.0, np.zeros(2, dtype=np.uint8)),
        lambda: readout_kernel.moves(np.ones((2, 3)), np.ones((6, 3)), 1.0, np.zeros(3, dtype=np.uint8)),
        lambda: kernel.hand_jacobian(transmits(("frictionless",)), np.ones((1, 3)), np.ones((2, 6, 1))),
    ],
)
def test_shapes_that_disagree_are_refused_not_read_past(call):
    with pytest.raises(ValueError):
        call()


def test_a_matrix_that_is_not_positive_definite_raises_linalg_error():
    with pytest.raises(np.linalg.LinAlgError):
        kernel.inverse_spd(np.array([[1.0, 2.0], [2.0, 1.0]]))


def test_the_readout_kernel_refuses_shapes_that_disagree():
    """Its loops read without bounds checks: the maps are checked once, the solution on every read."""
    from graspopt.solver.kernels.records import ReadGains, ReadoutMaps

    def reader_of(parts: tuple | list, *scales: float) -> readout_kernel.Reader:
        """The reader of the flat parts below: six maps, (l, q, b), the names, five gains."""
        return readout_kernel.Reader(
            ReadoutMaps(*parts[:6]), ReadGains(*parts[10:15]), tuple(parts[6:9]), parts[9], *scales
        )

    one, none, bonded = np.ones(1), np.ones(0), np.zeros(1, dtype=np.uint8)
    # l = 1, q = 0, b = 1: first is (4l, 2b + l + 12) = (4, 15), second (12, 1)
    kinds = np.zeros(0, dtype=np.uint8)
    good = (
        np.ones((4, 15)),
        np.ones(4),
        np.ones(4),
        np.zeros(4),
        np.zeros(4),
        np.ones((12, 1)),
        1,
        0,
        1,
        ["c"],
        one,
        one,
        bonded,
        none,
        kinds,
    )
    reader = reader_of(good, 1.0, 1e-12, 1e-6)
    reader.read(one, one, one, np.ones(6), np.ones(6))
    wrongs = [(0, np.ones((4, 9))), (1, np.ones(3)), (3, np.ones(3)), (4, np.ones(5)), (5, np.ones((11, 1))),
              (9, ["c", "d"]), (13, one), (14, bonded)]  # fmt: skip
    for k, wrong in wrongs:
        bad = list(good)
        bad[k] = wrong
        with pytest.raises(ValueError, match="shapes disagree"):
            reader_of(bad, 1.0, 1e-12, 1e-6)
    # moves rows that are neither Δq and the object's three nor those and the joints' motion
    odd = (np.ones((5, 15)), *(np.ones(5),) * 4)
    with pytest.raises(ValueError, match="shapes disagree"):
        reader_of((*odd, *good[5:]), 1.0, 1e-12, 1e-6)
    six = np.ones(6)
    for y, y0, t0, w, u in [(none, one, one, six, six), (one, one, np.ones(2), six, six), (one, one, one, one, six),
                            (one, one, one, six, one)]:  # fmt: skip
        for read in (reader.read, reader.read_arrays):
            with pytest.raises(ValueError, match="solution's shapes"):
                read(y, y0, t0, w, u)


def test_a_library_caller_keeps_its_blas_threads():
    """Solving in a process of the caller's own leaves its BLAS threads as they were (a fresh
    interpreter: in this one, another test may have held them for good)."""
    import subprocess
    import sys

    code = (
        "from threadpoolctl import threadpool_info\n"
        "def blas(): return [i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas']\n"
        "from graspopt.solver import solve\n"
        "from graspopt.solver.model.examples import example\n"
        "import graspopt.solver.kernels.bases\n"
        "before = blas()\n"
        "solve(example('paper-4.4'))\n"
        "assert blas() == before, (blas(), before)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


@pytest.mark.parametrize(
    "start",
    [
        # the CLI, on a command that computes (graspopt example loads no numerics)
        "import sys; from graspopt.cli import main; from graspopt.solver import example; "
        "sys.stdin = io.StringIO(json.dumps(example('paper-4.4'))); main(['solve', '-'])",
        "from graspopt.batch.local import _quiet_worker; _quiet_worker()",  # a batch worker
        "from graspopt.service.compute import _init_worker; _init_worker(2**20, 0, 1024)",  # a service worker
    ],
)
def test_the_processes_graspopt_runs_hold_blas_to_one_thread(start):
    import subprocess
    import sys

    code = (
        "import contextlib, io, json\n"
        f"with contextlib.redirect_stdout(io.StringIO()):\n    {start}\n"
        "from threadpoolctl import threadpool_info\n"
        "print(json.dumps([i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas']))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    threads = json.loads(out.stdout.strip().splitlines()[-1])
    assert threads and set(threads) == {1}, threads


def test_the_kernels_are_given_the_table_of_the_contact_models():
    """What the kernels are told of each model is read off the spec's table: its block's forces and
    moments, and its flags (the kernels know no model by name or number)."""
    from graspopt.solver.model.schema import CONTACT_MODELS

    names = tuple(CONTACT_MODELS)
    told = transmits(names)
    for i, name in enumerate(names):
        info = CONTACT_MODELS[name]
        assert told.forces[i] + told.moments[i] == info.size
        assert told.moments[i] == sum(info.moments) and not any(info.moments[: told.forces[i]])
        assert (bool(told.friction[i]), bool(told.torsion[i]), bool(told.bonded[i])) == (
            info.friction,
            info.torsion,
            info.bonded,
        ), name
    normals = np.tile([0.0, 0.0, 1.0], (len(names), 1))
    assert kernel.wrench_map(told, normals).shape == (6 * len(names), sum(i.size for i in CONTACT_MODELS.values()))
    with pytest.raises(ValueError, match="contact 0 transmits 2 forces"):
        bad = told._replace(forces=np.array([2, 3, 3, 3], dtype=np.intc))
        kernel.wrench_map(bad, normals)


def test_the_tie_rule_is_the_kernels_for_contacts_loads_and_directions():
    """grasp_margin (loads, directions) cuts where the read-out (contacts) does: one rule."""
    from graspopt.solver.kernels.reader import tie_cut
    from graspopt.solver.results.margins import TIE_TOLERANCE, grasp_margin

    for smallest in (-1e3, -2.0, -1.0, -1e-3, 0.0, 1e-3, 1.0, 5.0, 1e4):
        cut = tie_cut(smallest, TIE_TOLERANCE)
        assert cut == smallest + TIE_TOLERANCE * max(1.0, abs(smallest))
        nxt = np.nextafter(cut, np.inf)
        assert grasp_margin(["a", "b", "c"], [smallest, cut, nxt]) == (smallest, ["a", "b"])
