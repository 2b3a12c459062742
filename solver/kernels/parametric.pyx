# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The parametric cone program of a grasp with exact friction cones, assembled in one call.

solver/optimisation/statement.py states the problem term by term (``statement_of(…,
parametric=True)``): its docstrings say what each row means. This kernel writes its rows, with the cones and each row's
label (the limit it states, as ``ConeProgram.row_labels``), straight from the grasp's matrices:
written from the statement in Python, a new geometry's program is some four hundred numpy calls
on rows of a dozen numbers. Every program graspopt solves is made from these rows
(solver/optimisation/assembly.py); tests/test_assembly.py holds them to the same rows written
from the statement (tests/reference_program.py).

Variables ``x = (y, [s])``, parameters ``θ = (t0, y0, u_w)``; a constraint ``a·(x, θ) + c ∈ K`` is
stored as Clarabel's ``b − A x ∈ K``: ``A = −a_x``, ``A_θ = −a_θ`` and ``b0 = c``.
"""

import numpy as np

from libc.math cimport isfinite, sqrt

from .records import ProgramRows

cdef enum:  # objective codes (OBJECTIVE_CODE in solver/optimisation/assembly.py)
    MAX_MARGIN = 0
    NORMAL_SUM = 1
    SQUARED = 2
    MIN_EFFORT = 3
    MIN_CHANGE = 4


cdef enum:  # what a row limits: the index into ROW_KINDS (solver/kernels/records.py)
    MARGIN = 0
    NORMAL_FORCE_MIN = 1
    NORMAL_FORCE_MAX = 2
    BOXES = 3  # then, per box in the order written (torque, displacement, position, translation,
    # rotation), its upper side's, then its lower side's


cdef class Rows:
    """The program's rows as they are written: ``A`` (rows, n), ``A_θ`` (rows, l + e + 6) over
    ``θ = (t0, y0, u_w)``, ``b0``, each row's label ``(kind, contact or box, row)``, and the
    cones, consecutive nonnegative blocks merged (as ``program._Rows`` does)."""

    cdef double[:, ::1] A, At
    cdef double[::1] b
    cdef int[:, ::1] L
    cdef Py_ssize_t r, e, l
    cdef list cones

    def __init__(self, double[:, ::1] A, double[:, ::1] At, double[::1] b, int[:, ::1] L, Py_ssize_t e):
        self.A, self.At, self.b, self.L = A, At, b, L
        self.r, self.e, self.l, self.cones = 0, e, At.shape[1] - e - 6, []

    cdef void label(self, Py_ssize_t first, int kind, Py_ssize_t index, Py_ssize_t row) noexcept:
        """Label the rows written since ``first``."""
        cdef Py_ssize_t i
        for i in range(first, self.r):
            self.L[i, 0], self.L[i, 1], self.L[i, 2] = kind, <int> index, <int> row

    cdef void cone(self, str kind, Py_ssize_t size):
        cdef Py_ssize_t last = len(self.cones) - 1
        if kind == "nonneg" and last >= 0 and self.cones[last][0] == "nonneg":
            self.cones[last] = ("nonneg", self.cones[last][1] + size)
        else:
            self.cones.append((kind, size))


cdef void put(
    Rows rows, const double* y, double y_scale, const double* t, double t_scale, const double* y0, double y0_scale,
    double s, double c,
) noexcept:
    """Write the row ``a·(y, s, t0, y0) + c ∈ K`` with ``a = (y_scale y, s, t_scale t, y0_scale y0)``
    (a NULL vector: zeros), negated as Clarabel stores it, and move to the next row."""
    cdef Py_ssize_t j, r = rows.r, e = rows.e, l = rows.l
    for j in range(e):
        rows.A[r, j] = -(y_scale * y[j]) if y != NULL else 0.0
    if rows.A.shape[1] > e:
        rows.A[r, e] = -s
    for j in range(l):
        rows.At[r, j] = -(t_scale * t[j]) if t != NULL else 0.0
    for j in range(e):
        rows.At[r, l + j] = -(y0_scale * y0[j]) if y0 != NULL else 0.0
    rows.b[r] = c
    rows.r = r + 1


cdef void pair(
    Rows rows, const double* y, const double* t, const double* y0, double upper, double lower, int box,
    Py_ssize_t index, Py_ssize_t j,
) noexcept:
    """Row ``j`` of box ``index``, ``lower ≤ f ≤ upper`` for ``f = (y, t, −y0)`` (NULL: zeros), as
    the two rows ``upper − f ≥ 0`` and ``f − lower ≥ 0`` (an infinite side dropped, as
    ``program._limits`` does), labelled with the ``box``-th box kind's sides."""
    cdef Py_ssize_t first = rows.r
    if isfinite(upper):
        put(rows, y, -1.0, t, -1.0, y0, 1.0, 0.0, upper)
        rows.label(first, BOXES + 2 * box, index, j)
    first = rows.r
    if isfinite(lower):
        put(rows, y, 1.0, t, 1.0, y0, -1.0, 0.0, 0.0 - lower)
        rows.label(first, BOXES + 2 * box + 1, index, j)


cdef void contact_rows(
    const double[:, ::1] basis, const double[:, ::1] wrench_map, const double[:, :, ::1] tangents,
    const double[:, ::1] normals, const int[::1] forces, const int[::1] starts, const double[::1] torsion,
    double[:, :, ::1] rt, double[:, :, ::1] ry,
) noexcept:
    """Each contact's rows ``(f·o1, f·o2, f·n, (μ/γ) m·n)`` over t (``rt``, (k, 4, l)) and over y
    (``ry = rt · basis``, (k, 4, e)); a contact that transmits the normal force alone has it as
    its first row of t."""
    cdef Py_ssize_t l = basis.shape[0], e = basis.shape[1], k = normals.shape[0], i, a, c, j
    cdef double acc
    for i in range(k):
        if forces[i] == 1:
            rt[i, 2, starts[i]] = 1.0
            for c in range(e):
                ry[i, 2, c] = basis[starts[i], c]
            continue
        for c in range(l):
            for a in range(2):
                rt[i, a, c] = (tangents[i, a, 0] * wrench_map[6 * i, c] + tangents[i, a, 1] * wrench_map[6 * i + 1, c]
                               + tangents[i, a, 2] * wrench_map[6 * i + 2, c])
            rt[i, 2, c] = (normals[i, 0] * wrench_map[6 * i, c] + normals[i, 1] * wrench_map[6 * i + 1, c]
                           + normals[i, 2] * wrench_map[6 * i + 2, c])
            rt[i, 3, c] = torsion[i] * (normals[i, 0] * wrench_map[6 * i + 3, c]
                                        + normals[i, 1] * wrench_map[6 * i + 4, c]
                                        + normals[i, 2] * wrench_map[6 * i + 5, c])
        for a in range(4):
            for c in range(e):
                acc = 0.0
                for j in range(l):
                    acc += rt[i, a, j] * basis[j, c]
                ry[i, a, c] = acc


cdef void torque_map(const double[:, ::1] J, const double[:, ::1] basis, double[:, ::1] ty, double[:, ::1] tt) noexcept:
    """``τ = J^T t`` over y (``ty``, (q, e)) and t0 (``tt``, (q, l)), entries of round-off of the
    factors' size (1e-13 of ``‖J‖ ‖(basis, I)‖``) zeroed, as ``statement.statement_of`` does."""
    cdef Py_ssize_t l = basis.shape[0], e = basis.shape[1], q = J.shape[1], i, j, c
    cdef double norm_J = 0.0, norm_B = <double> l, cut, acc
    for j in range(l):
        for c in range(q):
            norm_J += J[j, c] * J[j, c]
        for c in range(e):
            norm_B += basis[j, c] * basis[j, c]
    cut = 1e-13 * (sqrt(norm_J) * sqrt(norm_B))
    for i in range(q):
        for c in range(e):
            acc = 0.0
            for j in range(l):
                acc += J[j, i] * basis[j, c]
            ty[i, c] = 0.0 if -cut <= acc <= cut else acc
        for c in range(l):
            tt[i, c] = 0.0 if -cut <= J[c, i] <= cut else J[c, i]


cdef tuple quadratic(
    int objective, Py_ssize_t moving, const double[:, ::1] basis, double[:, ::1] ty, double[:, ::1] tt
):
    """``(P, P_θ, P_θθ)`` of ``‖M (y, t0, y0, u_w)‖²``, ``P_full = 2 MᵀM``: M is t = (basis, I, 0, 0)
    (``min_force``, squared), τ = (τ_y, τ_t, 0, 0) (``min_effort``) or the first ``moving`` rows of
    y − y0 = (I, 0, −I, 0)."""
    cdef Py_ssize_t l = basis.shape[0], e = basis.shape[1], q = ty.shape[0], w = e + l + e + 6, i, a, c
    cdef Py_ssize_t m_rows = l if objective == SQUARED else (q if objective == MIN_EFFORT else moving)
    M_ = np.zeros((m_rows, w))
    full_ = np.zeros((w, w))
    cdef double[:, ::1] M = M_, full = full_
    cdef double acc
    for i in range(m_rows):
        if objective == SQUARED:
            for c in range(e):
                M[i, c] = basis[i, c]
            M[i, e + i] = 1.0
        elif objective == MIN_EFFORT:
            for c in range(e):
                M[i, c] = ty[i, c]
            for c in range(l):
                M[i, e + c] = tt[i, c]
        else:
            M[i, i] = 1.0
            M[i, e + l + i] = -1.0
    for a in range(w):
        for c in range(w):
            acc = 0.0
            for i in range(m_rows):
                acc += M[i, a] * M[i, c]
            full[a, c] = 2.0 * acc
    return full_[:e, :e].copy(), full_[:e, e:].copy(), full_[e:, e:].copy()


cdef class Statement:
    """What the program is written from, read off the records once and their shapes checked: the
    contacts' maps, friction and torsion, ``J``, the moves ``M_q`` (q, e) and ``M_u`` (6, e) where
    ``active``, the objective and the limits (a ``has_…`` flag per bound given)."""

    cdef const double[:, ::1] basis, wrench_map, normals, J, Mq, Mu
    cdef const double[:, :, ::1] tangents
    cdef const int[::1] forces, starts
    cdef const unsigned char[::1] frictional, twisting, bonded
    cdef const double[::1] friction, torsion, tau, dq, lower, upper
    cdef int code
    cdef Py_ssize_t moving, l, e, k, q
    cdef double margin, f_min, f_max, tb, rb
    cdef bint active, has_tau, has_dq, has_pos

    def __init__(self, const double[:, ::1] basis, contacts, const double[:, ::1] J, moves, objective, limits):
        transmits = contacts.transmits
        self.basis, self.J, self.wrench_map, self.normals = basis, J, contacts.wrench_map, contacts.normals
        self.tangents, self.forces, self.starts = contacts.tangents, transmits.forces, contacts.starts
        self.frictional, self.twisting, self.bonded = transmits.friction, transmits.torsion, transmits.bonded
        self.friction, self.torsion = contacts.friction, contacts.torsion
        self.code, self.moving, self.margin = objective.code, objective.moving, objective.margin
        self.f_min, self.f_max = limits.f_min, limits.f_max
        self.l, self.e, self.k, self.q = basis.shape[0], basis.shape[1], self.normals.shape[0], J.shape[1]
        self._contacts_checked()
        self.active = moves is not None
        if self.active:
            self.Mq, self.Mu = moves[0], moves[1]
            if (self.Mq.shape[0], self.Mq.shape[1], self.Mu.shape[0], self.Mu.shape[1]) != (self.q, self.e, 6, self.e):
                raise ValueError("program: the moves' shape")
        self._bounds(limits)

    cdef void _contacts_checked(self) except *:
        cdef Py_ssize_t l = self.l, k = self.k, i
        if (self.wrench_map.shape[0], self.wrench_map.shape[1], self.tangents.shape[0], self.tangents.shape[1],
                self.tangents.shape[2], self.normals.shape[1], self.forces.shape[0], self.starts.shape[0],
                self.friction.shape[0], self.torsion.shape[0], self.J.shape[0], self.frictional.shape[0],
                self.twisting.shape[0], self.bonded.shape[0]) != (6 * k, l, k, 2, 3, 3, k, k, k, k, l, k, k, k):
            raise ValueError("program: shapes disagree")
        if not 0 <= self.moving <= self.e:
            raise ValueError("program: the moving coordinates")
        for i in range(k):
            if not 0 <= self.starts[i] < l:
                raise ValueError("program: a contact's start")

    cdef void _bounds(self, limits) except *:
        """The boxes' bounds: the torques', and where the coordinates move the joints (``active``)
        the displacements', the positions' and the object's (NaN: none)."""
        q = self.q
        self.has_tau = limits.torque is not None
        self.has_dq = self.active and limits.displacement is not None
        self.has_pos = self.active and limits.positions is not None
        if self.has_tau:
            self.tau = limits.torque
        if self.has_dq:
            self.dq = limits.displacement
        if self.has_pos:
            self.lower, self.upper = limits.positions[0], limits.positions[1]
        if (self.has_tau and self.tau.shape[0] != q) or (self.has_dq and self.dq.shape[0] != q) or (
                self.has_pos and (self.lower.shape[0], self.upper.shape[0]) != (q, q)):
            raise ValueError("program: a bound's length")
        self.tb = limits.translation if self.active else float("nan")
        self.rb = limits.rotation if self.active else float("nan")

    cdef bint maximises(self) noexcept:
        """Whether the program maximises a margin ``s`` (max_margin with a contact that has one)."""
        cdef Py_ssize_t i
        for i in range(self.k):
            if self.code == MAX_MARGIN and not self.bonded[i]:
                return True
        return False

    cdef Py_ssize_t count(self) noexcept:
        """The program's rows: per contact its margin's and its normal force's, then each finite
        side of each box (a joint left out of a keyed bound has none)."""
        cdef Py_ssize_t count = 0, i
        cdef bint bounded = isfinite(self.f_max)
        for i in range(self.k):
            # the margin's: none (bonded), f_n alone, or a cone (μ f_n − s, f·o1, f·o2 [, (μ/γ) m_n])
            count += 0 if self.bonded[i] else (3 + self.twisting[i] if self.frictional[i] else 1)
            count += (0 if self.bonded[i] else 1) + (1 if bounded else 0)
        for i in range(self.q):
            if self.has_tau:
                count += 2 * isfinite(self.tau[i])
            if self.has_dq:
                count += 2 * isfinite(self.dq[i])
            if self.has_pos:
                count += isfinite(self.upper[i]) + isfinite(self.lower[i])
        return count + (6 if isfinite(self.tb) else 0) + (6 if isfinite(self.rb) else 0)


def parametric(const double[:, ::1] basis, contacts, const double[:, ::1] J, moves, objective, limits):
    """The :class:`~.records.ProgramRows` of the program over ``basis`` (l, e) that
    ``statement_of(…, parametric=True)`` states (tests/reference_program.py writes the same rows
    from it; offsets are 0), each row labelled.

    ``contacts``: a :class:`~.records.ContactRows`; ``J`` (l, q); ``moves``: ``(Δq map (q, e),
    Δu map (6, e))`` of the basis's coordinates (zero columns for a designable basis's preload),
    None in the internal subspace (no displacement boxes); ``objective``: an
    :class:`~.records.Objective`; ``limits``: the :class:`~.records.Limits` (solver/kernels/records.py).
    """
    cdef Statement s = Statement(basis, contacts, J, moves, objective, limits)
    cdef Py_ssize_t l = s.l, e = s.e
    rt_, ry_ = np.zeros((s.k, 4, l)), np.zeros((s.k, 4, e))
    ty_, tt_ = np.zeros((s.q, e)), np.zeros((s.q, l))
    cdef double[:, :, ::1] rt = rt_, ry = ry_
    cdef double[:, ::1] ty = ty_, tt = tt_
    contact_rows(basis, s.wrench_map, s.tangents, s.normals, s.forces, s.starts, s.torsion, rt, ry)
    torque_map(J, basis, ty, tt)
    cdef bint maximise = s.maximises()
    cdef Py_ssize_t n = e + 1 if maximise else e, count = s.count()
    A_, At_, b_, L_ = np.zeros((count, n)), np.zeros((count, l + e + 6)), np.zeros(count), np.zeros((count, 3), np.intc)
    cdef Rows rows = Rows(A_, At_, b_, L_, e)
    margin_rows(rows, s, rt, ry, maximise)
    normal_force_rows(rows, s, rt, ry)
    box_rows(rows, s, ty, tt)
    if rows.r != count:
        raise AssertionError("program: rows counted and written disagree")
    return objective_rows(s, rows, A_, b_, L_, At_, rt, ry, ty, tt, maximise)


cdef void margin_rows(Rows rows, Statement s, double[:, :, ::1] rt, double[:, :, ::1] ry, bint maximise):
    """Friction: each contact's ``margin_i ≥ s`` (maximised) or ``≥ m``; without friction a
    contact's margin is ``f_n``; a bonded contact has none."""
    cdef double s_const = 0.0 if maximise else s.margin, mu
    cdef Py_ssize_t i, a, j, first
    for i in range(s.k):
        if s.bonded[i]:
            continue
        first = rows.r
        mu = s.friction[i] if s.frictional[i] else 1.0
        put(rows, &ry[i, 2, 0], mu, &rt[i, 2, 0], mu, NULL, 0.0, -1.0 if maximise else 0.0, 0.0 - s_const)
        if not s.frictional[i]:
            rows.cone("nonneg", 1)
            rows.label(first, MARGIN, i, 0)
            continue
        for a in range(2 + s.twisting[i]):  # (f·o1, f·o2 [, (μ/γ) m_n])
            j = a if a < 2 else 3
            put(rows, &ry[i, j, 0], 1.0, &rt[i, j, 0], 1.0, NULL, 0.0, 0.0, 0.0)
        rows.cone("soc", 3 + s.twisting[i])
        rows.label(first, MARGIN, i, 0)


cdef void normal_force_rows(Rows rows, Statement s, double[:, :, ::1] rt, double[:, :, ::1] ry):
    """``f_n − f_min ≥ 0`` (not on a bonded contact) and ``f_max − f_n ≥ 0``, contact by contact."""
    cdef Py_ssize_t start = rows.r, i
    cdef bint bounded = isfinite(s.f_max)
    for i in range(s.k):
        if not s.bonded[i]:
            put(rows, &ry[i, 2, 0], 1.0, &rt[i, 2, 0], 1.0, NULL, 0.0, 0.0, 0.0 - s.f_min)
            rows.label(rows.r - 1, NORMAL_FORCE_MIN, i, 0)
        if bounded:
            put(rows, &ry[i, 2, 0], -1.0, &rt[i, 2, 0], -1.0, NULL, 0.0, 0.0, s.f_max)
            rows.label(rows.r - 1, NORMAL_FORCE_MAX, i, 0)
    rows.cone("nonneg", rows.r - start)


cdef void box_rows(Rows rows, Statement s, double[:, ::1] ty, double[:, ::1] tt):
    """The boxes, in ``problem._boxes``'s order (each present one counted in ``box``, as the
    problem lists them): ``τ = (τ_y, τ_t)``; ``Δq = M_q (y − y0)``; ``Δu = M_u (y − y0)``."""
    cdef Py_ssize_t box = 0, start, i, a, l = s.l, e = s.e
    cdef double bound
    if s.has_tau:
        start = rows.r
        for i in range(s.q):
            pair(rows, &ty[i, 0], &tt[i, 0], NULL, s.tau[i], -s.tau[i], 0, box, i)
        rows.cone("nonneg", rows.r - start)
        box += 1
    if s.has_dq:
        start = rows.r
        for i in range(s.q):
            pair(rows, &s.Mq[i, 0], NULL, &s.Mq[i, 0], s.dq[i], -s.dq[i], 1, box, i)
        rows.cone("nonneg", rows.r - start)
        box += 1
    if s.has_pos:
        start = rows.r
        for i in range(s.q):
            pair(rows, &s.Mq[i, 0], NULL, &s.Mq[i, 0], s.upper[i], s.lower[i], 2, box, i)
        rows.cone("nonneg", rows.r - start)
        box += 1
    for a in range(2):  # the object's translation (Δr: rows 0–2 of Δu), then its rotation (Δφ)
        bound = s.tb if a == 0 else s.rb
        if isfinite(bound):
            start = rows.r
            for i in range(3 * a, 3 * a + 3):  # Δu_i = u_w,i + M_u (y − y0): u_w enters as t0 does
                pair(rows, &s.Mu[i, 0], NULL, &s.Mu[i, 0], bound, -bound, 3 + a, box, i - 3 * a)
                rows.At[rows.r - 2, l + e + i], rows.At[rows.r - 1, l + e + i] = 1.0, -1.0
            rows.cone("nonneg", rows.r - start)
            box += 1


cdef objective_rows(
    Statement s, Rows rows, A_, b_, L_, At_, double[:, :, ::1] rt, double[:, :, ::1] ry, double[:, ::1] ty,
    double[:, ::1] tt, bint maximise,
):
    """The :class:`~.records.ProgramRows` with the objective: ``−s``, ``Σ f_n`` over every contact
    (in order), or a square (:func:`quadratic`)."""
    cdef Py_ssize_t l = s.l, e = s.e, n = A_.shape[1], i, c
    q0_, qt_ = np.zeros(n), np.zeros(l + e + 6)
    cdef double[::1] q0 = q0_, qt = qt_
    if maximise:
        q0[e] = -1.0
        return ProgramRows(None, q0_, A_, b_, rows.cones, L_, e, At_, np.zeros((n, l + e + 6)), qt_, np.zeros((l + e + 6, l + e + 6)))
    if s.code == NORMAL_SUM:
        for i in range(s.k):
            for c in range(e):
                q0[c] = q0[c] + ry[i, 2, c]
            for c in range(l):
                qt[c] = qt[c] + rt[i, 2, c]
        return ProgramRows(None, q0_, A_, b_, rows.cones, L_, None, At_, np.zeros((n, l + e + 6)), qt_, np.zeros((l + e + 6, l + e + 6)))
    P, P_t, P_tt = quadratic(s.code, s.moving, s.basis, ty, tt)
    return ProgramRows(P, q0_, A_, b_, rows.cones, L_, None, At_, P_t, qt_, P_tt)


def csc(const double[:, ::1] m):
    """``(data, indices, indptr)``: the dense ``m`` in compressed-sparse-column form, exact zeros
    dropped, each column's rows ascending (what Clarabel's constructor reads: the program's ``A``
    and ``P`` are made dense, by rows, and set up once per geometry)."""
    cdef Py_ssize_t rows = m.shape[0], cols = m.shape[1], i, j, n = 0
    indptr_ = np.zeros(cols + 1, dtype=np.int64)
    cdef long long[::1] indptr = indptr_
    for j in range(cols):
        for i in range(rows):
            if m[i, j] != 0.0:
                n += 1
        indptr[j + 1] = n
    data_ = np.empty(n)
    indices_ = np.empty(n, dtype=np.int64)
    cdef double[::1] data = data_
    cdef long long[::1] indices = indices_
    n = 0
    for j in range(cols):
        for i in range(rows):
            if m[i, j] != 0.0:
                data[n] = m[i, j]
                indices[n] = i
                n += 1
    return data_, indices_, indptr_
