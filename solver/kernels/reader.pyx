# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The read-out of a solution: solver/results/readout.py says what the two products and the
round-off cuts are. ``maps`` stacks the products' matrices once per compiled grasp; a
``Reader`` holds them and its ``read`` does their arithmetic and writes the result's lists and
dicts in one call (a control loop pays it on every solve)."""

import numpy as np

from cpython.mem cimport PyMem_Free, PyMem_Malloc
from libc.math cimport fabs, sqrt

from .records import Largest, Reading, ReadoutMaps


cdef double largest_abs(const double* x, Py_ssize_t n, const double* by) noexcept:
    """max |x_i| (times ``by_i`` when given), 0 for none."""
    cdef double top = 0.0, a
    cdef Py_ssize_t i
    for i in range(n):
        a = fabs(x[i]) * by[i] if by != NULL else fabs(x[i])
        if a > top:
            top = a
    return top


cdef tuple largest_of(const double* x, Py_ssize_t n, const unsigned char* kinds, unsigned char kind):
    """``(max |x_i|, i)`` over the ``i`` whose ``kinds[i] == kind`` (every ``i`` when ``kinds`` is
    NULL), the first of equals; ``(0.0, -1)`` for none."""
    cdef double top = 0.0
    cdef Py_ssize_t i, at = -1
    for i in range(n):
        if kinds != NULL and kinds[i] != kind:
            continue
        if at < 0 or fabs(x[i]) > top:
            top, at = fabs(x[i]), i
    return top, at


cdef list floats(const double* v, Py_ssize_t n):
    """``v[:n]`` as a list of Python floats."""
    cdef list out = [0.0] * n
    cdef Py_ssize_t i
    for i in range(n):
        out[i] = v[i]
    return out


cpdef double tie_cut(double smallest, double tie):
    """The largest value that ties with ``smallest``: within ``tie`` of it, relative and absolute
    (in N for margins). The one tie rule of the package: the weakest contacts of a result here,
    the weakest loads of a design and directions of an evaluation (results/margins.py)."""
    return smallest + tie * (fabs(smallest) if fabs(smallest) > 1.0 else 1.0)


cdef class Reader:
    """``read(y, y0, t0, w, u)`` on one compiled grasp's maps (from :func:`maps`), their shapes
    checked once here: a control loop reads on every solve, and passing the dozen arrays each
    call cost more than the products' arithmetic."""

    cdef const double[:, ::1] first, second
    cdef const double[::1] inverse_units, part_units, y_gains, u_gains, normal_gains, cone_gains, torque_gains
    cdef const unsigned char[::1] bonded, prismatic
    cdef list names
    cdef bint moves, motion
    cdef Py_ssize_t l, q, b, k
    cdef double length_scale, round_off, tie

    def __init__(self, maps, gains, sizes, list names, double length_scale, double round_off, double tie):
        """``maps``: a :class:`~.records.ReadoutMaps` (from :func:`maps`); ``gains``: the
        :class:`~.records.ReadGains`; ``sizes``: ``(l, q, b)``, the components of t, the joints
        and the solution's coordinates; ``names``: the contacts'."""
        cdef const double[:, ::1] first = maps.first, second = maps.second
        cdef const double[::1] inverse_units = maps.inverse_units, part_units = maps.part_units
        cdef const double[::1] y_gains = maps.y_gains, u_gains = maps.u_gains
        cdef const double[::1] normal_gains = gains.normal, cone_gains = gains.cone, torque_gains = gains.torque
        cdef const unsigned char[::1] bonded = gains.bonded, prismatic = gains.prismatic
        cdef int l = sizes[0], q = sizes[1], b = sizes[2]
        cdef Py_ssize_t rows = first.shape[0], cols = first.shape[1], k = len(names)
        if (cols, inverse_units.shape[0], part_units.shape[0], y_gains.shape[0], u_gains.shape[0], second.shape[1],
                second.shape[0]) != (2 * b + l + 12, rows, rows, rows, rows, l, 12 * k + q) \
                or (normal_gains.shape[0], cone_gains.shape[0], bonded.shape[0]) != (k, k, k) \
                or (torque_gains.shape[0], prismatic.shape[0]) != (q, q) \
                or rows not in (4 * l, 4 * l + q + 18, 4 * l + 2 * q + 18):
            raise ValueError("read-out: shapes disagree")
        self.moves, self.motion = rows > 4 * l, rows == 4 * l + 2 * q + 18
        self.first, self.second, self.inverse_units, self.part_units = first, second, inverse_units, part_units
        self.y_gains, self.u_gains = y_gains, u_gains
        self.normal_gains, self.cone_gains, self.bonded, self.torque_gains = normal_gains, cone_gains, bonded, torque_gains
        self.prismatic, self.names, self.l, self.q, self.b, self.k = prismatic, names, l, q, b, k
        self.length_scale, self.round_off, self.tie = length_scale, round_off, tie

    def read(
        self, const double[::1] y, const double[::1] y0, const double[::1] t0, const double[::1] w,
        const double[::1] u,
    ):
        """The :class:`~.records.Reading` (t, load, active, preload, Δq, Δu, Δu_load, Δu_active,
        motion, contacts, torques, margin, weakest, largest) of the solution ``y`` at ``(y0, t0)``
        under the load ``w``, whose object displacement with the set-points held is ``u``: the first product's rows with round-off
        set to 0 (the four displacements None without moves, the joints' motion None without
        the servos' compliance), each contact's entry (12 rows of the second product each), the
        joint torques, the smallest of the contacts' margins and the contacts within ``tie`` of
        it in input order (relative, and absolute in N; None, [] when no contact has one), and
        ``largest``: of the joints' motion (their set-points' without it), the largest |·| of a
        revolute joint and its index, of a prismatic one and its index, then of the object's
        whole displacement |Δφ| and its axis, |Δr| and its axis (0.0 and -1 where there is none;
        None without moves).

        Re-entrant: its work space is the call's own (threads share a compiled grasp)."""
        cdef Py_ssize_t rows = self.first.shape[0], cols = self.first.shape[1], k = self.k, q = self.q
        cdef double* work = self._work(y, y0, t0, w, u)
        try:
            return self._read(y, y0, t0, w, u, work, work + cols, work + cols + rows, work + cols + rows + 12 * k + q)
        finally:
            PyMem_Free(work)

    cdef double* _work(
        self, const double[::1] y, const double[::1] y0, const double[::1] t0, const double[::1] w,
        const double[::1] u,
    ) except NULL:
        """A read's work space (z, v, the second product, the margins), the solution's shapes checked
        first: the loops read without bounds checks. The caller frees it."""
        cdef Py_ssize_t l = self.l, q = self.q, b = self.b, k = self.k
        if (y.shape[0], y0.shape[0], t0.shape[0], w.shape[0], u.shape[0]) != (b, b, l, 6, 6):
            raise ValueError("read-out: the solution's shapes disagree")
        cdef double* work = <double*> PyMem_Malloc((self.first.shape[1] + self.first.shape[0] + 12 * k + q + k) * sizeof(double))
        if work == NULL:
            raise MemoryError()
        return work

    cdef double _first(
        self, const double[::1] y, const double[::1] y0, const double[::1] t0, const double[::1] w,
        const double[::1] u, double* z, double* v,
    ):
        """The first product of ``z = (y, y0, t0, w, u)`` into ``v`` with round-off set to 0; its
        forces' round-off ``eps`` [N] returned (the second product's cut)."""
        cdef Py_ssize_t l = self.l, b = self.b, i, j
        cdef Py_ssize_t rows = self.first.shape[0], cols = self.first.shape[1]
        for j in range(b):
            z[j], z[b + j] = y[j], y0[j]
        for j in range(l):
            z[2 * b + j] = t0[j]
        for j in range(6):
            z[2 * b + l + j] = w[j]
            z[2 * b + l + 6 + j] = u[j]
        cdef double acc, eps, y_cut = 0.0, u_cut = 0.0, cut
        for i in range(rows):
            acc = 0.0
            for j in range(cols):
                acc += self.first[i, j] * z[j]
            v[i] = acc
        eps = self.round_off * largest_abs(&v[0], rows, &self.inverse_units[0])
        if self.moves:
            y_cut = self.round_off * largest_abs(&z[0], 2 * b, NULL)
            for j in range(6):  # rotations through L, as the maps' gains take them
                acc = fabs(u[j]) * (1.0 if j < 3 else self.length_scale)
                u_cut = acc if acc > u_cut else u_cut
            u_cut = self.round_off * u_cut
        for i in range(rows):
            cut = eps * self.part_units[i] + y_cut * self.y_gains[i] + u_cut * self.u_gains[i]
            if fabs(v[i]) <= cut:
                v[i] = 0.0
        return eps

    cdef object _read(
        self, const double[::1] y, const double[::1] y0, const double[::1] t0, const double[::1] w,
        const double[::1] u, double* z, double* v, double* s, double* margins,
    ):
        cdef Py_ssize_t l = self.l, q = self.q, k = self.k, i, j, end = 12 * k
        cdef double eps = self._first(y, y0, t0, w, u, z, v), cut
        contacts = self._contacts(v, eps, s, margins)
        torques = [0.0 if fabs(s[end + j]) <= eps * self.torque_gains[j] else s[end + j] for j in range(q)]
        cdef double smallest = 0.0
        cdef Py_ssize_t first_margin = self._smallest(margins, &smallest)
        least, weakest = None, []
        if first_margin >= 0:  # every contact tied with the smallest, in input order
            least = smallest
            cut = tie_cut(smallest, self.tie)
            for i in range(first_margin, k):
                if not self.bonded[i] and margins[i] <= cut:
                    weakest.append(self.names[i])
        dq = du = du_load = du_active = motion = largest = None
        cdef Py_ssize_t at_q = 4 * l, at_u = 4 * l + q, at_joints
        if self.moves:  # rows: Δq, Δu, its load and active parts, then the joints' motion
            dq, du, du_load, du_active = floats(&v[at_q], q), floats(&v[at_u], 6), floats(&v[at_u + 6], 6), floats(&v[at_u + 12], 6)
            at_joints = at_q
            if self.motion:
                at_joints = at_u + 18
                motion = floats(&v[at_joints], q)
            largest = (
                largest_of(&v[at_joints], q, &self.prismatic[0] if q else NULL, 0)
                + largest_of(&v[at_joints], q, &self.prismatic[0] if q else NULL, 1)
                + largest_of(&v[at_u + 3], 3, NULL, 0)
                + largest_of(&v[at_u], 3, NULL, 0)
            )
        return Reading(
            floats(&v[0], l), floats(&v[l], l), floats(&v[2 * l], l), floats(&v[3 * l], l),
            dq, du, du_load, du_active, motion, contacts, torques, least, weakest,
            None if largest is None else Largest(*largest),
        )

    cdef Py_ssize_t _smallest(self, const double* margins, double* smallest) noexcept:
        """The first contact that has a margin (-1: none), and the smallest margin into ``smallest``."""
        cdef Py_ssize_t i, first_margin = -1
        for i in range(self.k):
            if not self.bonded[i] and (first_margin < 0 or margins[i] < smallest[0]):
                smallest[0] = margins[i]
                first_margin = i if first_margin < 0 else first_margin
        return first_margin

    def read_arrays(
        self, const double[::1] y, const double[::1] y0, const double[::1] t0, const double[::1] w,
        const double[::1] u,
    ):
        """``(t, Δq, margin)`` of :meth:`read`, the same numbers, as two arrays (``Δq`` None without
        moves) and a float (None: no contact has a margin), with no entry, list or dict written:
        a control loop's read-out. Re-entrant."""
        cdef Py_ssize_t l = self.l, q = self.q, k = self.k, i
        cdef Py_ssize_t rows = self.first.shape[0], cols = self.first.shape[1]
        cdef double* work = self._work(y, y0, t0, w, u)
        cdef double* v = work + cols
        cdef double* margins = work + cols + rows + 12 * k + q
        cdef double eps, smallest = 0.0
        cdef double[::1] into
        try:
            eps = self._first(y, y0, t0, w, u, work, v)
            self._margins(v, eps, work + cols + rows, margins)
            t, dq = np.empty(l), None
            into = t
            for i in range(l):
                into[i] = v[i]
            if self.moves:
                dq = np.empty(q)
                into = dq
                for i in range(q):
                    into[i] = v[4 * l + i]
            return t, dq, smallest if self._smallest(margins, &smallest) >= 0 else None
        finally:
            PyMem_Free(work)

    def contacts(self, const double[::1] t):
        """Each contact's entry (as in :meth:`read`) of the forces ``t`` (l) [N, N·m], with
        round-off of ``t``'s own largest force set to 0: one contact table for every result."""
        cdef Py_ssize_t l = self.l, k = self.k
        if t.shape[0] != l:
            raise ValueError("read-out: the forces' shape disagrees")
        cdef double eps = self.round_off * largest_abs(&t[0] if l else NULL, l, &self.inverse_units[0] if l else NULL)
        cdef double* work = <double*> PyMem_Malloc((12 * k + self.q + k + 1) * sizeof(double))
        if work == NULL:
            raise MemoryError()
        try:
            return self._contacts(&t[0] if l else NULL, eps, work, work + 12 * k + self.q)
        finally:
            PyMem_Free(work)

    cdef void _margins(self, const double* t, double eps, double* s, double* margins) noexcept:
        """The second product of the clean ``t`` into ``s`` (12 k + q) and each contact's margin into
        ``margins`` (k; not written for a bonded one), round-off ``eps`` set to 0."""
        cdef Py_ssize_t l = self.l, q = self.q, k = self.k, i, j, r, per = 12
        cdef double acc, fn, tx, ty, tz, tm, margin
        for i in range(per * k + q):
            acc = 0.0
            for j in range(l):
                acc += self.second[i, j] * t[j]
            s[i] = acc
        for i in range(k):
            if self.bonded[i]:
                continue
            r = per * i
            fn = s[r + 6]
            tx, ty, tz, tm = s[r + 8], s[r + 9], s[r + 10], s[r + 11]
            margin = self.normal_gains[i] * fn - self.cone_gains[i] * sqrt(tx * tx + ty * ty + tz * tz + tm * tm)
            margins[i] = 0.0 if fabs(margin) <= eps else margin

    cdef list _contacts(self, const double* t, double eps, double* s, double* margins):
        """The second product of the clean ``t`` into ``s`` (12 k + q), each contact's margin into
        ``margins`` (k; not written for a bonded one) and their entries, round-off ``eps`` set to 0."""
        cdef Py_ssize_t k = self.k, i, r, per = 12
        cdef double fn, mn, ft, moment_eps = eps * self.length_scale
        self._margins(t, eps, s, margins)
        contacts = []
        for i in range(k):
            r = per * i
            fn, mn = s[r + 6], s[r + 7]
            ft = sqrt(s[r + 8] * s[r + 8] + s[r + 9] * s[r + 9] + s[r + 10] * s[r + 10])
            reported = None if self.bonded[i] else margins[i]
            contacts.append(
                {
                    "name": self.names[i],
                    "force": [s[r], s[r + 1], s[r + 2]],
                    "moment": [s[r + 3], s[r + 4], s[r + 5]],
                    "normal_force": 0.0 if fabs(fn) <= eps else fn,
                    "tangential_force": 0.0 if ft <= eps else ft,
                    "normal_moment": 0.0 if fabs(mn) <= moment_eps else mn,
                    "margin": reported,
                }
            )
        return contacts

    def joint_displacement(self, const double[::1] y, const double[::1] y0):
        """``Δq`` of the change from ``y0`` to ``y`` (b each) [rad or m], as :meth:`read` reports it
        (the same rows, the same round-off cut); None without moves."""
        cdef Py_ssize_t b = self.b, q = self.q, l = self.l, i, j, at = 4 * self.l
        if (y.shape[0], y0.shape[0]) != (b, b):
            raise ValueError("read-out: the solution's shapes disagree")
        if not self.moves:
            return None
        cdef double acc, cut = self.round_off * max(largest_abs(&y[0] if b else NULL, b, NULL),
                                                    largest_abs(&y0[0] if b else NULL, b, NULL))
        out = [0.0] * q
        for i in range(q):
            acc = 0.0
            for j in range(b):
                acc += self.first[at + i, j] * y[j]
            for j in range(b):
                acc += self.first[at + i, b + j] * y0[j]
            out[i] = 0.0 if fabs(acc) <= cut * self.y_gains[at + i] else acc
        return out


def moves(const double[:, ::1] joints, const double[:, ::1] obj, double length_scale,
          const unsigned char[::1] prismatic):
    """``(M, g)`` of ``Decomposition.displacement_map`` (solver/subspaces/decomposition.py says
    why): ``(Δq, Δu) = M Δy`` stacked (q + 6, e), and ``g`` the row sums of ``|M|``. Round-off is
    cut in two steps: the object's entries within 1e-12 of the largest of both maps, in metres per
    unit (rotations and revolute joints through L, ``prismatic`` (q,) 1 on a slide joint: where the
    joints move and the object cannot, it is reported still); then each map's entries within 1e-12
    of its own largest."""
    cdef Py_ssize_t q = joints.shape[0], e = joints.shape[1], i, j
    if obj.shape[0] != 6 or obj.shape[1] != e or prismatic.shape[0] != q:
        raise ValueError("read-out moves: shapes disagree")
    cdef double top = 0.0, cut, a, unit
    M_ = np.empty((q + 6, e))
    g_ = np.zeros(q + 6)
    cdef double[:, ::1] M = M_
    cdef double[::1] g = g_
    for i in range(q):  # the object's motion that is round-off of the joints' or its own scale
        unit = 1.0 if prismatic[i] else length_scale
        for j in range(e):
            top = fabs(joints[i, j] * unit) if fabs(joints[i, j] * unit) > top else top
    for i in range(6):
        unit = 1.0 if i < 3 else length_scale
        for j in range(e):
            top = fabs(obj[i, j] * unit) if fabs(obj[i, j] * unit) > top else top
    for i in range(6):
        unit = 1.0 if i < 3 else length_scale
        cut = 1e-12 * top / unit
        for j in range(e):
            a = obj[i, j]
            M[q + i, j] = 0.0 if fabs(a) <= cut else a
    top = 0.0
    for i in range(q):
        for j in range(e):
            top = fabs(joints[i, j]) if fabs(joints[i, j]) > top else top
    cut = 1e-12 * top
    for i in range(q):
        for j in range(e):
            a = joints[i, j]
            M[i, j] = 0.0 if fabs(a) <= cut else a
            g[i] += fabs(M[i, j])
    top = 0.0
    for i in range(6):
        unit = 1.0 if i < 3 else length_scale
        for j in range(e):
            top = fabs(M[q + i, j] * unit) if fabs(M[q + i, j] * unit) > top else top
    for i in range(6):
        unit = 1.0 if i < 3 else length_scale
        cut = 1e-12 * top / unit
        for j in range(e):
            a = M[q + i, j]
            M[q + i, j] = 0.0 if fabs(a) <= cut else a
            g[q + i] += fabs(M[q + i, j])
    return M_, g_


def maps(
    const double[:, ::1] basis, const double[:, ::1] load_map, moving_y, moving_u,
    const double[::1] unit_scale, const double[:, ::1] normals, const double[:, ::1] wrench_map,
    const double[::1] torsion, const double[:, ::1] J, double length_scale,
):
    """The read-out's stacked maps (solver/results/readout.py), a :class:`~.records.ReadoutMaps`.

    ``basis`` (l, b); ``load_map`` G_K^+ (l, 6); ``moving_y`` (m, b) and ``moving_u`` (m, 6) the
    displacements' rows as maps of ``y − y0`` and of the load's object displacement ``u``, or
    both None; ``wrench_map`` (6k, l); ``J`` (l, q). A row's gains, how far round-off of
    ``(y, y0)`` and of ``u`` (rotations through ``length_scale``) moves it, are its row sums.
    """
    cdef Py_ssize_t l = basis.shape[0], b = basis.shape[1], k = normals.shape[0], q = J.shape[1]
    cdef Py_ssize_t i, j, c, r, extra = 0
    cdef const double[:, ::1] My
    cdef const double[:, ::1] Mu
    if moving_y is not None:
        My, Mu = moving_y, moving_u
        extra = My.shape[0]
        if My.shape[1] != b or (Mu.shape[0], Mu.shape[1]) != (extra, 6):
            raise ValueError("read-out maps: the moves' shape")
    if (load_map.shape[0], load_map.shape[1], unit_scale.shape[0], normals.shape[1], wrench_map.shape[0],
            wrench_map.shape[1], torsion.shape[0], J.shape[0]) != (l, 6, l, 3, 6 * k, l, k, l):
        raise ValueError("read-out maps: shapes disagree")
    cdef Py_ssize_t rows = 4 * l + extra, cols = 2 * b + l + 12
    # columns: y (b), y0 (b), t0 (l), w (6), u (6); rows: t, load, active, preload (l each) [, moves]
    first_ = np.zeros((rows, cols))
    cdef double[:, ::1] first = first_
    for i in range(l):
        for c in range(b):
            first[i, c] = basis[i, c]  # t = t0 + B y
            first[2 * l + i, c] = basis[i, c]  # active = B y
        first[i, 2 * b + i] = 1.0
        first[3 * l + i, 2 * b + i] = 1.0  # preload = t0 − load
        for c in range(6):
            first[l + i, 2 * b + l + c] = -load_map[i, c]  # load = −G_K^+ w
            first[3 * l + i, 2 * b + l + c] = load_map[i, c]
    units_, inverse_ = np.zeros(rows), np.zeros(rows)
    y_gains_, u_gains_ = np.zeros(rows), np.zeros(rows)
    cdef double[::1] units = units_, inverse = inverse_, y_gains = y_gains_, u_gains = u_gains_
    for i in range(extra):  # a move = My (y − y0) + Mu u
        for c in range(b):
            first[4 * l + i, c] = My[i, c]
            first[4 * l + i, b + c] = -My[i, c]
            y_gains[4 * l + i] += fabs(My[i, c])
        for c in range(6):
            first[4 * l + i, 2 * b + l + 6 + c] = Mu[i, c]
            u_gains[4 * l + i] += fabs(Mu[i, c]) / (1.0 if c < 3 else length_scale)
    for r in range(4):
        for i in range(l):
            units[r * l + i] = unit_scale[i]
            inverse[r * l + i] = 1.0 / unit_scale[i] if unit_scale[i] > 0.0 else 0.0
    # per contact: its rows of the wrench map; n^T and I − n n^T on its force; n^T on its moment
    second_ = np.zeros((12 * k + q, l))
    cdef double[:, ::1] second = second_
    cdef double n0, n1, n2, f0, f1, f2, fn, mn
    for i in range(k):
        n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
        r = 12 * i
        for c in range(l):
            for j in range(6):
                second[r + j, c] = wrench_map[6 * i + j, c]
            f0, f1, f2 = wrench_map[6 * i, c], wrench_map[6 * i + 1, c], wrench_map[6 * i + 2, c]
            fn = n0 * f0 + n1 * f1 + n2 * f2
            mn = n0 * wrench_map[6 * i + 3, c] + n1 * wrench_map[6 * i + 4, c] + n2 * wrench_map[6 * i + 5, c]
            second[r + 6, c] = fn
            second[r + 7, c] = mn
            second[r + 8, c] = (1.0 - n0 * n0) * f0 - n0 * n1 * f1 - n0 * n2 * f2
            second[r + 9, c] = -n1 * n0 * f0 + (1.0 - n1 * n1) * f1 - n1 * n2 * f2
            second[r + 10, c] = -n2 * n0 * f0 - n2 * n1 * f1 + (1.0 - n2 * n2) * f2
            second[r + 11, c] = torsion[i] * mn
    for j in range(q):  # then J^T
        for c in range(l):
            second[12 * k + j, c] = J[c, j]
    return ReadoutMaps(first_, inverse_, units_, y_gains_, u_gains_, second_)
