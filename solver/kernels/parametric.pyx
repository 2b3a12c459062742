# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The parametric cone program of a grasp with exact friction cones, assembled in one call.

solver/optimisation/problem.py states the problem (``build_problem(…, parametric=True)``): its
docstrings say what each row means. This kernel writes its rows, with the cones and each row's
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
    factors' size (1e-13 of ``‖J‖ ‖(basis, I)‖``) zeroed, as ``problem.build_problem`` does."""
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


def parametric(const double[:, ::1] basis, contacts, const double[:, ::1] J, moves, objective, limits):
    """The :class:`~.records.ProgramRows` of the program over ``basis`` (l, e) that
    ``build_problem(…, parametric=True)`` states (tests/reference_program.py writes the same rows
    from it; offsets are 0), each row labelled.

    ``contacts``: a :class:`~.records.ContactRows`; ``J`` (l, q); ``moves``: ``(Δq map (q, e),
    Δu map (6, e))`` of the basis's coordinates (zero columns for a designable basis's preload),
    None in the internal subspace (no displacement boxes); ``objective``: an
    :class:`~.records.Objective`; ``limits``: the :class:`~.records.Limits` (solver/kernels/records.py).
    """
    cdef const double[:, ::1] wrench_map = contacts.wrench_map, normals = contacts.normals
    cdef const double[:, :, ::1] tangents = contacts.tangents
    transmits = contacts.transmits
    cdef const int[::1] forces = transmits.forces, starts = contacts.starts
    cdef const unsigned char[::1] frictional = transmits.friction, twisting = transmits.torsion
    cdef const unsigned char[::1] bonded = transmits.bonded
    cdef const double[::1] friction = contacts.friction, torsion = contacts.torsion
    cdef int code = objective.code
    cdef Py_ssize_t moving = objective.moving
    cdef double margin = objective.margin, f_min = limits.f_min, f_max = limits.f_max
    torque_bound, displacement_bound, position_bounds = limits.torque, limits.displacement, limits.positions
    translation_bound, rotation_bound = limits.translation, limits.rotation
    cdef Py_ssize_t l = basis.shape[0], e = basis.shape[1], k = normals.shape[0], q = J.shape[1], i, a
    if (wrench_map.shape[0], wrench_map.shape[1], tangents.shape[0], tangents.shape[1], tangents.shape[2],
            normals.shape[1], forces.shape[0], starts.shape[0], friction.shape[0], torsion.shape[0],
            J.shape[0], frictional.shape[0], twisting.shape[0], bonded.shape[0]) != (6 * k, l, k, 2, 3, 3, k, k, k, k, l, k, k, k):
        raise ValueError("program: shapes disagree")
    if not 0 <= moving <= e:
        raise ValueError("program: the moving coordinates")
    for i in range(k):
        if not 0 <= starts[i] < l:
            raise ValueError("program: a contact's start")
    cdef const double[:, ::1] Mq
    cdef const double[:, ::1] Mu
    cdef bint active = moves is not None
    if active:
        Mq, Mu = moves[0], moves[1]
        if (Mq.shape[0], Mq.shape[1], Mu.shape[0], Mu.shape[1]) != (q, e, 6, e):
            raise ValueError("program: the moves' shape")
    cdef const double[::1] tau, dq, lower, upper
    cdef bint has_tau = torque_bound is not None, has_dq = active and displacement_bound is not None
    cdef bint has_pos = active and position_bounds is not None
    if has_tau:
        tau = torque_bound
    if has_dq:
        dq = displacement_bound
    if has_pos:
        lower, upper = position_bounds[0], position_bounds[1]
    if (has_tau and tau.shape[0] != q) or (has_dq and dq.shape[0] != q) or (
            has_pos and (lower.shape[0], upper.shape[0]) != (q, q)):
        raise ValueError("program: a bound's length")
    cdef double tb = translation_bound if active else float("nan")
    cdef double rb = rotation_bound if active else float("nan")

    rt_, ry_ = np.zeros((k, 4, l)), np.zeros((k, 4, e))
    ty_, tt_ = np.zeros((q, e)), np.zeros((q, l))
    cdef double[:, :, ::1] rt = rt_, ry = ry_
    cdef double[:, ::1] ty = ty_, tt = tt_
    contact_rows(basis, wrench_map, tangents, normals, forces, starts, torsion, rt, ry)
    torque_map(J, basis, ty, tt)

    cdef bint maximise = False
    for i in range(k):
        maximise = maximise or (code == MAX_MARGIN and not bonded[i])
    cdef Py_ssize_t n = e + 1 if maximise else e
    cdef bint bounded = isfinite(f_max)
    cdef Py_ssize_t count = 0  # the rows, counted to size the arrays, then written
    for i in range(k):
        # the margin's: none (bonded), f_n alone, or a cone (μ f_n − s, f·o1, f·o2 [, (μ/γ) m_n])
        count += 0 if bonded[i] else (3 + twisting[i] if frictional[i] else 1)
        count += (0 if bonded[i] else 1) + (1 if bounded else 0)
    for i in range(q):  # a bound's infinite sides (a joint left out of a keyed bound) have no row
        if has_tau:
            count += 2 * isfinite(tau[i])
        if has_dq:
            count += 2 * isfinite(dq[i])
        if has_pos:
            count += isfinite(upper[i]) + isfinite(lower[i])
    count += (6 if isfinite(tb) else 0) + (6 if isfinite(rb) else 0)
    A_, At_, b_, L_ = np.zeros((count, n)), np.zeros((count, l + e + 6)), np.zeros(count), np.zeros((count, 3), np.intc)
    cdef Rows rows = Rows(A_, At_, b_, L_, e)

    # friction: margin_i ≥ s (maximised) or ≥ m; without friction a contact's margin is f_n
    cdef double s_const = 0.0 if maximise else margin, mu
    cdef Py_ssize_t j, first
    for i in range(k):
        if bonded[i]:
            continue
        first = rows.r
        mu = friction[i] if frictional[i] else 1.0
        put(rows, &ry[i, 2, 0], mu, &rt[i, 2, 0], mu, NULL, 0.0, -1.0 if maximise else 0.0, 0.0 - s_const)
        if not frictional[i]:
            rows.cone("nonneg", 1)
            rows.label(first, MARGIN, i, 0)
            continue
        for a in range(2 + twisting[i]):  # (f·o1, f·o2 [, (μ/γ) m_n])
            j = a if a < 2 else 3
            put(rows, &ry[i, j, 0], 1.0, &rt[i, j, 0], 1.0, NULL, 0.0, 0.0, 0.0)
        rows.cone("soc", 3 + twisting[i])
        rows.label(first, MARGIN, i, 0)

    # f_n − f_min ≥ 0 (not on a bonded contact) and f_max − f_n ≥ 0, contact by contact
    cdef Py_ssize_t start = rows.r
    for i in range(k):
        if not bonded[i]:
            put(rows, &ry[i, 2, 0], 1.0, &rt[i, 2, 0], 1.0, NULL, 0.0, 0.0, 0.0 - f_min)
            rows.label(rows.r - 1, NORMAL_FORCE_MIN, i, 0)
        if bounded:
            put(rows, &ry[i, 2, 0], -1.0, &rt[i, 2, 0], -1.0, NULL, 0.0, 0.0, f_max)
            rows.label(rows.r - 1, NORMAL_FORCE_MAX, i, 0)
    rows.cone("nonneg", rows.r - start)

    # the boxes, in problem._boxes's order (each present one counted in ``box``, as the problem
    # lists them): τ = (τ_y, τ_t); Δq = M_q (y − y0); Δu = M_u (y − y0)
    cdef Py_ssize_t box = 0
    if has_tau:
        start = rows.r
        for i in range(q):
            pair(rows, &ty[i, 0], &tt[i, 0], NULL, tau[i], -tau[i], 0, box, i)
        rows.cone("nonneg", rows.r - start)
        box += 1
    if has_dq:
        start = rows.r
        for i in range(q):
            pair(rows, &Mq[i, 0], NULL, &Mq[i, 0], dq[i], -dq[i], 1, box, i)
        rows.cone("nonneg", rows.r - start)
        box += 1
    if has_pos:
        start = rows.r
        for i in range(q):
            pair(rows, &Mq[i, 0], NULL, &Mq[i, 0], upper[i], lower[i], 2, box, i)
        rows.cone("nonneg", rows.r - start)
        box += 1
    cdef double bound
    for a in range(2):  # the object's translation (Δr: rows 0–2 of Δu), then its rotation (Δφ)
        bound = tb if a == 0 else rb
        if isfinite(bound):
            start = rows.r
            for i in range(3 * a, 3 * a + 3):  # Δu_i = u_w,i + M_u (y − y0): u_w enters as t0 does
                pair(rows, &Mu[i, 0], NULL, &Mu[i, 0], bound, -bound, 3 + a, box, i - 3 * a)
                rows.At[rows.r - 2, l + e + i], rows.At[rows.r - 1, l + e + i] = 1.0, -1.0
            rows.cone("nonneg", rows.r - start)
            box += 1
    if rows.r != count:
        raise AssertionError("program: rows counted and written disagree")

    # the objective: −s, Σ f_n over every contact (in order), or a square
    q0_, qt_ = np.zeros(n), np.zeros(l + e + 6)
    cdef double[::1] q0 = q0_, qt = qt_
    cdef Py_ssize_t c
    if maximise:
        q0[e] = -1.0
        return ProgramRows(None, q0_, A_, b_, rows.cones, L_, e, At_, np.zeros((n, l + e + 6)), qt_, np.zeros((l + e + 6, l + e + 6)))
    if code == NORMAL_SUM:
        for i in range(k):
            for c in range(e):
                q0[c] = q0[c] + ry[i, 2, c]
            for c in range(l):
                qt[c] = qt[c] + rt[i, 2, c]
        return ProgramRows(None, q0_, A_, b_, rows.cones, L_, None, At_, np.zeros((n, l + e + 6)), qt_, np.zeros((l + e + 6, l + e + 6)))
    P, P_t, P_tt = quadratic(code, moving, basis, ty, tt)
    return ProgramRows(P, q0_, A_, b_, rows.cones, L_, None, At_, P_t, qt_, P_tt)
