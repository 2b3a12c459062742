"""docs/method.md, the decomposition invariants on hundreds of random grasps, and the direct formula for E."""

from __future__ import annotations

import numpy as np
import pytest
from graspopt.solver import SpecError, decompose, grasp_matrices, parse_spec
from graspopt.solver.model.examples import example, example_names
from graspopt.solver.subspaces.decomposition import Decomposition
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.linalg import block_diag, orth

from tests import reference_decomposition as numpy_decomposition
from tests.strategies import grasp_specs, in_millimetres, opposed_frictionless, rotated, rotations

SETTINGS = settings(max_examples=300)
#: Relative singular values within this band are rank-ambiguous: between the decomposition's rank
#: tolerance and the direct formula's, with a decade's margin on each side.
ANY_TOLERANCE = (1e-10, 1e-4)


def decomposition(spec: dict) -> Decomposition:
    return decompose(grasp_matrices(parse_spec(spec)))


def scaled(d: Decomposition, m: np.ndarray) -> np.ndarray:
    """Rows of a t-indexed matrix with moments divided by the length scale (all in N)."""
    s = np.where(d.matrices.is_moment, d.matrices.length_scale, 1.0)
    return m / s[:, None]


def span(d: Decomposition, m: np.ndarray) -> np.ndarray:
    """A basis of R(m) (physical units), orthonormal in the scaled coordinates."""
    s = np.where(d.matrices.is_moment, d.matrices.length_scale, 1.0)
    return orth(m / s[:, None], rcond=1e-9) * s[:, None] if m.size else m


def assert_same_span(x: np.ndarray, y: np.ndarray, tol: float = 1e-6) -> None:
    assert x.shape[1] == y.shape[1], f"dimensions differ: {x.shape[1]} vs {y.shape[1]}"
    if x.shape[1] == 0:
        return
    qx = orth(x)
    residual = y - qx @ (qx.T @ y)
    assert np.linalg.norm(residual) <= tol * np.linalg.norm(y)


@SETTINGS
@given(grasp_specs())
def test_subspace_invariants(spec):
    d = decomposition(spec)
    m = d.matrices
    l, q = m.J.shape
    G, K, Kinv = m.G, m.K, m.compliance
    scale = np.linalg.norm(G) * np.linalg.norm(K)

    assert np.linalg.norm(G @ d.A) <= 1e-9 * np.linalg.norm(G) * np.linalg.norm(d.A)
    assert d.h == l - d.rank_G
    assert d.e <= min(d.h, q)
    # R(E) ⊕ R(P) = N(G)
    assert d.e + d.p == d.h
    assert_same_span(scaled(d, d.A), scaled(d, np.hstack([d.E, d.P])))
    # mutual K^{-1}-orthogonality of R(K G^T), R(E), R(P)
    bases = [span(d, K @ G.T), span(d, d.E), span(d, d.P)]
    for i, j in [(0, 1), (0, 2), (1, 2)]:
        a, b = bases[i], bases[j]
        if a.size and b.size:
            na = np.sqrt(np.einsum("ij,ik,kj->j", a, Kinv, a))
            nb = np.sqrt(np.einsum("ij,ik,kj->j", b, Kinv, b))
            assert np.abs((a.T @ Kinv @ b) / np.outer(na, nb)).max() < 1e-7
    # eq. 11: the joint and object displacements produce the active change
    dy = np.linspace(1.0, 2.0, d.e)
    dq, du = d.active_to_joints @ dy, d.active_to_object @ dy
    assert np.allclose(K @ (m.J @ dq - G.T @ du), d.E @ dy, rtol=0, atol=1e-7 * max(1.0, scale))


@SETTINGS
@given(grasp_specs(max_joints=6))
def test_the_joint_map_is_the_least_norm_one_and_the_fiber_moves_no_force(spec):
    """Δq = active_to_joints Δy produces E Δy through the forward map M and is the pseudo-inverse's
    least-norm solution; the fiber N spans N(M) (r = q − e), and along it the object follows."""
    d = decomposition(spec)
    m = d.matrices
    M = forward_map(m)
    q = m.J.shape[1]
    scale = max(1.0, float(np.abs(d.E).max(initial=0.0)))
    np.testing.assert_allclose(M @ d.active_to_joints, d.E, rtol=0, atol=1e-9 * scale)
    least = np.linalg.pinv(M / m.unit_scale[:, None], rcond=1e-10) @ (d.E / m.unit_scale[:, None])
    big = max(1e-300, float(np.abs(least).max(initial=0.0)))
    np.testing.assert_allclose(d.active_to_joints, least, rtol=0, atol=1e-9 * big)
    N = d.fiber
    assert N.shape == (q, q - d.e)
    np.testing.assert_allclose(N.T @ N, np.eye(q - d.e), atol=1e-12)
    # M's singular values beyond e are what the rank decision (on the equilibrated Q) cut as round-off
    Ms = M / m.unit_scale[:, None]
    sv = np.linalg.svd(Ms, compute_uv=False)
    # (and where M is all round-off, e = 0, its size is K J's times the rank tolerance)
    floor = 1e-9 * float(np.abs(m.K @ m.J / m.unit_scale[:, None]).max(initial=0.0))
    assert np.abs(Ms @ N).max(initial=0.0) <= 1e-7 * sv.max(initial=0.0) + floor, (sv, d.e)
    np.testing.assert_allclose(m.J @ N, m.G.T @ d.fiber_to_object, atol=1e-12)
    np.testing.assert_allclose(N.T @ d.active_to_joints, 0.0, atol=1e-12 * big)


def test_of_the_paper_examples_only_4_3_has_a_joint_motion_that_moves_no_force():
    for name in ("paper-4.1", "paper-4.2", "paper-4.4"):
        d = decomposition(example(name))
        assert d.fiber.shape[1] == 0 == d.matrices.J.shape[1] - d.e
    # 4.3: turning the whole finger about joint 1 carries the object rigidly (about x, through 0)
    spec = example("paper-4.3")
    d = decomposition(spec)
    (n,) = d.fiber.T
    assert np.allclose(np.abs(n), [1, 0, 0])
    du = d.fiber_to_object[:, 0] * n[0]
    assert np.allclose(du[3:], [1, 0, 0]) and np.allclose(du[:3], np.cross(du[3:], spec["reference_point"]))
    assert np.allclose(d.active_to_joints[0], 0.0)  # the least Δq does not turn it


@SETTINGS
@given(grasp_specs(), st.lists(st.floats(-10, 10), min_size=36, max_size=36))
def test_split_adds_up_and_is_unique(spec, values):
    d = decomposition(spec)
    l = d.matrices.J.shape[0]
    t = np.resize(np.array(values), l)
    load, active, preload = d.split(t)
    assert np.allclose(load + active + preload, t, atol=1e-8 * max(1.0, np.abs(t).max()))
    # each part lies in its subspace: splitting a part returns it
    assert np.allclose(d.split(active)[1], active, atol=1e-8 * max(1.0, np.abs(t).max()))
    assert np.allclose(
        d.matrices.G @ (active + preload), 0.0, atol=1e-8 * np.linalg.norm(d.matrices.G) * max(1, np.abs(t).max())
    )


@SETTINGS
@given(grasp_specs())
def test_active_subspace_equals_the_direct_formula(spec):
    """R(E) = R((I − G_K^+ G) K J), the proof of Proposition 1 computed literally."""
    d = decomposition(spec)
    m = d.matrices
    G, K, J = m.G, m.K, m.J
    gk = K @ G.T @ np.linalg.pinv(G @ K @ G.T, rcond=1e-10, hermitian=True)
    direct = scaled(d, (np.eye(len(K)) - gk @ G) @ K @ J)
    s = np.linalg.svd(direct, compute_uv=False) if direct.size else np.zeros(0)
    # relative to ‖KJ‖, not to the product itself: the product may be pure round-off
    ratio = s / max(float(np.linalg.norm(scaled(d, K @ J))), 1e-300)
    # the two rank decisions take different tolerances in different coordinates (the decomposition
    # 1e-9 of its equilibrated blocks, this one 1e-7 of ‖KJ‖); where a singular value lies between
    # them (about 1 grasp in 200 drawn), the rank is a matter of tolerance, not of the formula: such a
    # grasp is not drawn (ANY_TOLERANCE), so the comparison is of two answers each decision agrees on
    assume(not np.any((ratio > ANY_TOLERANCE[0]) & (ratio < ANY_TOLERANCE[1])))
    rank = int(np.count_nonzero(ratio > 1e-7))
    assert rank == d.e
    # every column of the direct product lies in R(E)
    if d.e:
        qe = orth(scaled(d, d.E))
        assert np.linalg.norm(direct - qe @ (qe.T @ direct)) <= 1e-6 * np.linalg.norm(direct)


@settings(max_examples=100)
@given(grasp_specs())
def test_subspaces_do_not_depend_on_the_unit_of_length(spec):
    d_m, d_mm = decomposition(spec), decomposition(in_millimetres(spec))
    assert (d_m.rank_G, d_m.e, d_m.p) == (d_mm.rank_G, d_mm.e, d_mm.p)
    # t in N·mm is D t in N·m, and D is absorbed by the moment scaling
    assert_same_span(scaled(d_m, d_m.E), scaled(d_mm, d_mm.E))
    assert_same_span(scaled(d_m, d_m.P), scaled(d_mm, d_mm.P))


def _component_rotation(spec: dict, R: np.ndarray) -> np.ndarray:
    blocks = {"frictionless": [np.eye(1)], "hard_finger": [R], "soft_finger": [R, np.eye(1)], "complete": [R, R]}
    return block_diag(*[b for c in spec["contacts"] for b in blocks[c["model"]]])


@settings(max_examples=100)
@given(grasp_specs(), rotations())
def test_subspaces_rotate_with_the_scene(spec, R):
    d, d_rot = decomposition(spec), decomposition(rotated(spec, R))
    T = _component_rotation(spec, R)
    assert (d.rank_G, d.e, d.p) == (d_rot.rank_G, d_rot.e, d_rot.p)
    assert_same_span(scaled(d_rot, T @ d.E), scaled(d_rot, d_rot.E))
    assert_same_span(scaled(d_rot, T @ d.P), scaled(d_rot, d_rot.P))


def test_unresisted_motions_and_unbalanced_load_are_reported():
    spec = opposed_frictionless([0, 0, -9.81])
    d = decomposition(spec)
    assert (d.rank_G, d.h) == (1, 1)
    assert d.unresisted.shape == (6, 5)
    # every reported twist is free: G^T Δu = 0, and the y translation is not among them
    assert np.allclose(d.matrices.G.T @ d.unresisted, 0.0)
    assert np.linalg.matrix_rank(np.hstack([d.unresisted, [[0], [1], [0], [0], [0], [0]]])) == 6
    w = np.array([0, 0, -9.81, 0, 0, 0])
    assert np.allclose(d.unbalanced_load(w), w)
    assert not d.unbalanced_load(np.array([0, 3.0, 0, 0, 0, 0])).any()


@pytest.mark.parametrize("tol", [1e-12, 1e-9, 1e-6])
def test_rank_tolerance_is_reported_and_used(tol):
    from graspopt.solver import analyse
    from graspopt.solver.model.examples import example

    spec = example("paper-4.3") | {"rank_tolerance": tol}
    a = analyse(spec)
    assert a["rank_tolerance"] == tol
    assert (a["e"], a["p"]) == (2, 4)


def _coefficients(basis: np.ndarray, other: np.ndarray) -> np.ndarray:
    """``R`` with ``other = basis R`` (least squares; the caller checks the residual)."""
    return np.linalg.lstsq(basis, other, rcond=None)[0] if basis.size else np.zeros((0, other.shape[1]))


def _signs(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """±1 per column: the sign that brings a column of ``y`` nearer that of ``x``."""
    return np.where((x * y).sum(axis=0) < 0.0, -1.0, 1.0)


def forward_map(m) -> np.ndarray:
    """``M`` with ``Δt = M Δq`` when ``Δu`` follows from equilibrium (``G Δt = 0``), from its
    definition ``K (I − G^T (G K G^T)^+ G K) J``."""
    K, G, J = m.K, m.G, m.J
    return K @ (J - G.T @ np.linalg.pinv(G @ K @ G.T) @ G @ K @ J)


def _assert_kernel_matches_numpy(m) -> None:
    """The compiled kernel against the numpy formulation of the same steps, to round-off: the same
    ranks; the canonical bases (P, unresisted: up to a tie's sign) and G_K^+ entry by entry; A, E and R(G), whose SVD
    bases may turn within a repeated singular value, as spans, with the maps turning alongside E."""
    got = decompose(m)
    rank_G, A, E, P, GK, to_joints, to_object, unresisted, range_G = numpy_decomposition.decompose(
        m.G, m.J, m.K, m.unit_scale, m.length_scale
    )
    assert (got.rank_G, got.e, got.p) == (rank_G, E.shape[1], P.shape[1])
    scale = np.abs(np.hstack([GK, np.zeros((GK.shape[0], 1))])).max()
    np.testing.assert_allclose(got.GK_pinv, GK, rtol=0, atol=1e-10 * max(scale, 1e-300))
    # a column's sign follows its largest entry, which round-off picks where two entries tie
    np.testing.assert_allclose(got.P, P * _signs(got.P, P), rtol=0, atol=1e-9 * max(1.0, m.length_scale))
    np.testing.assert_allclose(got.unresisted, unresisted * _signs(got.unresisted, unresisted), rtol=0, atol=1e-9)
    for mine, theirs in [(got.A, A), (got.range_G, range_G)]:
        assert_same_span(mine, theirs, tol=1e-9)
    assert_same_span(scaled(got, got.E), scaled(got, E), tol=1e-9)
    turn = _coefficients(scaled(got, E), scaled(got, got.E))  # got.E = E turn
    # the fiber, canonical (a basis of the subspace alone, signs fixed): entry by entry
    N, X = numpy_decomposition.joint_fiber(m, got.GK_pinv, got.e)
    assert got.fiber.shape == N.shape
    np.testing.assert_allclose(got.fiber, N, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.fiber_to_object, X, rtol=0, atol=1e-9 * max(1.0, np.abs(X).max(initial=0.0)))
    # the Δq maps, the least-norm ones: the numpy maps turned alongside E, their part along the
    # fiber taken out (test_the_joint_map_is_the_least_norm_one_… holds that against the pseudo-inverse)
    joints, obj = to_joints @ turn, to_object @ turn
    along = N.T @ joints
    for mine, expected in [(got.active_to_joints, joints - N @ along), (got.active_to_object, obj - X @ along)]:
        np.testing.assert_allclose(mine, expected, rtol=0, atol=1e-8 * max(1.0, np.abs(expected).max(initial=0.0)))
    # the load's displacement map: the kernel's (G K G^T)^-1 at rank 6, else the least-norm solve;
    # against the least-norm solution of its definition K G^T X = G_K^+, in scaled wrench units
    sw = np.array([1.0, 1.0, 1.0, m.length_scale, m.length_scale, m.length_scale])
    X = np.linalg.lstsq(m.K @ m.G.T, got.GK_pinv, rcond=None)[0] * sw[:, None] * sw
    np.testing.assert_allclose(got.load_to_object * sw[:, None] * sw, X, rtol=0, atol=1e-10 * np.abs(X).max())


@SETTINGS
@given(grasp_specs())
def test_the_compiled_kernel_computes_what_the_numpy_formulation_does(spec):
    _assert_kernel_matches_numpy(grasp_matrices(parse_spec(spec)))


@pytest.mark.parametrize("name", example_names())
def test_the_compiled_kernel_matches_numpy_on_every_shipped_example(name):
    try:
        s = parse_spec(example(name))
    except SpecError:
        pytest.skip("an example of a bad spec")
    _assert_kernel_matches_numpy(grasp_matrices(s))


def test_the_kernel_refuses_shapes_that_disagree():
    """Its loops read without bounds checks: a G of the wrong height must not be read past."""
    from graspopt.solver.kernels import bases as kernel
    from graspopt.solver.linalg import probe

    with pytest.raises(ValueError, match="shapes disagree"):
        kernel.decompose(np.ones((5, 3)), np.ones((3, 1)), np.eye(3), np.ones(3), 1.0, 1e-9, probe)
