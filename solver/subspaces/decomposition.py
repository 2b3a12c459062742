"""Active and preload internal forces (docs/method.md, the decomposition, Bicchi's Propositions 1–2).

All rank decisions are taken in *scaled* coordinates, where a contact-force
vector ``t`` becomes ``t~ = S^{-1} t`` with ``S = diag(1 on forces, L on
moments)`` and a wrench ``w~ = S_w^{-1} w`` with ``S_w = diag(1, 1, 1, L, L,
L)``; ``L`` is the grasp's length scale. In these coordinates every row of
``Q = [A, −KJ, KG^T]`` is in newtons, so equilibrating its columns makes the
blocks comparable, and the result does not depend on the unit of length.

Bases returned are in physical units: ``E = S E~`` and ``P = S P~`` where
``E~`` and ``P~`` have orthonormal columns.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from ..kernels import bases as kernel
from ..kernels import reader as readout_kernel
from ..kinematics.matrices import GraspMatrices
from ..linalg import Array, chop, probe


@dataclass(frozen=True)
class Reported:
    """``E`` and ``P`` with round-off entries set to 0 (a result's bases, when asked for)."""

    E: Array
    P: Array


@dataclass(frozen=True)
class Decomposition:
    """The subspaces of one grasp and the maps between them.

    Attributes
    ----------
    A : (l, h) basis of the internal forces N(G).
    E : (l, e) basis of the active internal forces.
    P : (l, p) basis of the preload (passive) internal forces.
    GK_pinv : (l, 6) K-weighted pseudo-inverse ``K G^T (G K G^T)^+``.
    active_to_joints : (q, e) ``Δq = active_to_joints @ Δy`` [rad or m per N], the least-norm
        ``Δq`` that produces ``Δt = E Δy`` (orthogonal to ``fiber``).
    active_to_object : (6, e) ``Δu = active_to_object @ Δy`` (``Δr`` [m], ``Δφ`` [rad]) of that ``Δq``.
    fiber : (q, r) orthonormal basis ``N`` of the joint motions that change no contact force, the
        null space of ``M = K (I − G^T (G K G^T)^+ G K) J`` (``r = q − e``): the hand carrying the
        object rigidly, or links that touch nothing move.
    fiber_to_object : (6, r) the object's motion along each of them.
    unresisted : (6, k) object twists no contact resists (columns, max entry 1).
    range_G : (6, rank_G) orthonormal basis of R(G) in scaled wrench coordinates.
    """

    rank_G: int
    A: Array
    E: Array
    P: Array
    GK_pinv: Array
    active_to_joints: Array
    active_to_object: Array
    fiber: Array
    fiber_to_object: Array
    unresisted: Array
    range_G: Array
    tolerance: float
    matrices: GraspMatrices
    GKGt_pinv: Array  # (6, 6) the kernel's (G K G^T)^+, made on its way to G_K^+ (load_to_object)

    @functools.cached_property
    def reported(self) -> Reported:
        """The bases as results report them: round-off (1e-12 of their unit scale) as 0."""
        unit = 1e-12 * self.matrices.unit_scale[:, None]
        return Reported(chop(self.E, unit), chop(self.P, unit))

    @functools.cached_property
    def reported_unresisted(self) -> Array:
        """The unresisted motions (largest entry 1) with round-off entries set to 0: every result's
        analysis block has them, and only some its bases (:attr:`reported`)."""
        return chop(self.unresisted, 1e-12)

    @functools.cached_property
    def displacement_map(self) -> tuple[Array, Array]:
        """``(M, g)``: ``(Δq, Δu) = M Δy`` stacked (q + 6, e), and the row sums of ``|M|``, how far
        an error in ``y`` can move each component (for round-off bounds). Entries that are
        round-off are zeroed: the object's within 1e-12 of both maps' scale, in metres per unit
        (rotations and revolute joints through L), so that where the joints move and the object
        cannot, it is reported still, not moved by 1e-18; then each map's within 1e-12 of its own.
        Compiled (solver/kernels/reader.pyx ``moves``): a new geometry pays it for its read-out."""
        return self._moves(self.active_to_joints, self.active_to_object)

    @functools.cached_property
    def fiber_displacement_map(self) -> tuple[Array, Array]:
        """:attr:`displacement_map` of ``(Δy, z)``: ``Δq = M_q Δy + N z``, ``Δu = M_u Δy + X z``
        (q + 6, e + r), for programs that also move along the fiber."""
        joints = np.hstack([self.active_to_joints, self.fiber])
        return self._moves(joints, np.hstack([self.active_to_object, self.fiber_to_object]))

    def _moves(self, joints: Array, obj: Array) -> tuple[Array, Array]:
        m = self.matrices
        return readout_kernel.moves(joints, obj, m.length_scale, m.prismatic.astype(np.uint8))

    def weighted(self, weights: Array) -> Decomposition:
        """The decomposition whose ``Δq`` maps give the least ``‖W Δq‖`` (``W = diag(weights)``,
        [1/rad or 1/m]) rather than the least ``‖Δq‖``: the fiber's basis made W-orthonormal
        (``N^T W² N = I``, the same subspace) and the maps' part along it, in that metric,
        removed (docs/method.md, the joint displacements)."""
        if not self.fiber.shape[1]:  # one Δq per force change: nothing to choose
            return self
        w2 = np.asarray(weights, dtype=float) ** 2
        R = np.linalg.cholesky(self.fiber.T @ (w2[:, None] * self.fiber)).T  # N^T W² N = R^T R
        # float64 stated: the stubs type a solve's result as any float
        fiber = np.asarray(np.linalg.solve(R.T, self.fiber.T).T, dtype=np.float64)  # N R^{-1}
        to_fiber = np.asarray(np.linalg.solve(R.T, self.fiber_to_object.T).T, dtype=np.float64)
        along = fiber.T @ (w2[:, None] * self.active_to_joints)
        return dataclasses.replace(
            self,
            active_to_joints=self.active_to_joints - fiber @ along,
            active_to_object=self.active_to_object - to_fiber @ along,
            fiber=fiber,
            fiber_to_object=to_fiber,
        )

    @functools.cached_property
    def load_to_object(self) -> Array:
        """(6, 6) ``(G K G^T)^+``: the object's displacement ``Δu`` (``Δr`` [m], ``Δφ`` [rad]) under a
        load change ``Δw`` [N, N·m] with the joints' set-points held, the ``X`` with
        ``K G^T X = G_K^+``. Unique when G has rank 6: ``(G K G^T)^{-1}``, which the decomposition
        made on its way to ``G_K^+``; else the least-norm one, no motion along the twists no
        contact resists. Entries that are round-off of the map's own scale (1e-12 of it, in metres
        per newton: rotations and moments through L) are 0: an object that cannot move so is
        reported still."""
        if self.rank_G == 6:
            return self.GKGt_pinv
        KGt = self.matrices.K @ self.matrices.G.T
        X = np.asarray(np.linalg.lstsq(KGt, self.GK_pinv, rcond=None)[0])
        s = self._wrench_scale
        return chop(X, 1e-12 * float(np.abs(s[:, None] * X * s).max(initial=0.0)) / (s[:, None] * s))

    def load_displacement(self, w: Array, reference: Array | None) -> Array:
        """``Δu`` of the load ``w`` [N, N·m] from the reference state: the current forces
        ``reference`` (l,) [N, N·m], which balance ``−G t_c``, or the unloaded state (None).
        Components within what round-off of the sum (1e-12 of its terms) can make are 0."""
        G, X = self.matrices.G, self.load_to_object
        change = w if reference is None else w + G @ reference
        size = np.abs(w) if reference is None else np.abs(w) + np.abs(G) @ np.abs(reference)
        return chop(X @ change, 1e-12 * (np.abs(X) @ size))

    @property
    def h(self) -> int:
        return self.A.shape[1]

    @property
    def e(self) -> int:
        return self.E.shape[1]

    @property
    def p(self) -> int:
        return self.P.shape[1]

    @functools.cached_property
    def _wrench_scale(self) -> Array:
        L = self.matrices.length_scale
        return np.array([1.0, 1.0, 1.0, L, L, L])

    def load_part(self, w: Array) -> Array:
        """``−G_K^+ w`` [N, N·m]: the load sharing with the joints held still."""
        return -(self.GK_pinv @ w)  # the same numbers as (−G_K^+) w, without negating the matrix

    def unbalanced_load(self, w: Array) -> Array:
        """Component of the load ``w`` outside R(G) [N, N·m] (zero when it balances)."""
        if self.rank_G == 6:  # the contacts resist every wrench: nothing to project
            return np.zeros(6)
        sw = self._wrench_scale
        ws = w / sw
        res = ws - self.range_G @ (self.range_G.T @ ws)
        if float(res @ res) <= self.tolerance**2 * max(float(ws @ ws), 1e-300):
            return np.zeros(6)
        return res * sw

    @functools.cached_property
    def coordinate_maps(self) -> tuple[Array, Array]:
        """``(Y_E, Y_P)``, (e, l) and (p, l): the coefficients of the K^{-1}-orthogonal projections
        of a ``t`` onto ``E`` and ``P`` are ``Y t`` (a controller passes measured forces every call,
        and a product is cheaper than factoring each time)."""

        def coefficients(basis: Array) -> Array:
            cb = self.matrices.compliance @ basis
            return np.asarray(np.linalg.solve(basis.T @ cb, cb.T), dtype=float)

        return coefficients(self.E), coefficients(self.P)

    def active_coordinates(self, t: Array) -> Array:
        """``y`` such that ``E y`` is the active part of ``t``."""
        return self.coordinate_maps[0] @ t

    def preload_coordinates(self, t: Array) -> Array:
        """``s`` such that ``P s`` is the preload part of ``t``."""
        return self.coordinate_maps[1] @ t

    def split(self, t: Array) -> tuple[Array, Array, Array]:
        """Unique split of ``t`` into (load, active, preload) parts [N, N·m].

        The parts lie in R(KG^T), R(E), R(P), which are mutually orthogonal in
        the compliance metric, so each is a K^{-1}-orthogonal projection.
        """
        load = self.GK_pinv @ (self.matrices.G @ t)
        active = self.E @ self.active_coordinates(t)
        preload = self.P @ self.preload_coordinates(t)
        return load, active, preload


def decompose(m: GraspMatrices, tol: float = 1e-9) -> Decomposition:
    """Active/preload decomposition of a grasp (eq. 10 and Proposition 2).

    Parameters
    ----------
    m
        The grasp's matrices.
    tol
        Rank tolerance: relative for the scaled ``G`` and the column-equilibrated
        ``Q``, ``J^T`` and ``Q0``; absolute for ``A B01``, a product of
        orthonormal factors. ``e = h − p`` then follows (see below).

    The steps, in scaled coordinates (the kernel, solver/kernels/bases.pyx, carries them
    out; its comments follow them):

    1. One SVD of the scaled ``G`` gives R(G), ``A~`` (an orthonormal basis of N(G)) and the
       twists no contact resists, from one rank decision.
    2. Proposition 2: R(P) = N(G) ∩ N(J^T), from the null space of ``[A~, −C~]`` with ``C~`` an
       orthonormal basis of N(J^T) (``J^T`` with unit columns); ``A~ B0``'s singular values are
       all 1, so its rank is cut absolutely. The basis is made canonical, signs fixed.
    3. Proposition 1, eq. 10: the null space of ``Q = [A~, −KJ, KG^T]`` (unit columns) gives
       ``(B1, B2, B3)``; R(E) is the K^{-1}-orthogonal complement of R(P) in N(G), so
       ``e = h − p`` exactly, and E~ is taken as the ``h − p`` leading directions of ``A~ B1``
       (deciding both ranks separately can count a borderline direction twice). The same
       coefficients give ``Δq = B2 lift Δy`` and ``Δu = B3 lift Δy``.
    4. ``G_K^+ = K G^T (G K G^T)^+``, the inverse cut at rank G in scaled wrench units.
    5. Where ``q > e``, the fiber: the joint motions that change no contact force, ``N`` an
       orthonormal basis of the null space of ``M = (I − G_K^+ G) K J`` (rows in scaled units),
       made canonical, and the object's motion ``X`` along them (``J N = G^T X``, least squares);
       the ``Δq`` maps then lose their part along it (the least-norm ones). docs/method.md, the
       fiber.
    """
    made = kernel.decompose(m.G, m.J, m.K, m.unit_scale, m.length_scale, tol, probe)
    rank_G, A, E, P, GK_pinv, to_joints, to_object, unresisted, range_G, inverse, fiber, fiber_to_object = made
    return Decomposition(
        rank_G=rank_G,
        A=A,
        E=E,
        P=P,
        GK_pinv=GK_pinv,
        active_to_joints=to_joints,
        active_to_object=to_object,
        fiber=fiber,
        fiber_to_object=fiber_to_object,
        unresisted=unresisted,
        range_G=range_G,
        tolerance=tol,
        matrices=m,
        GKGt_pinv=inverse,
    )
