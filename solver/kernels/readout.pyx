# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The read-out of a solution: solver/results/readout.py says what the two products and the
round-off cuts are; this is their arithmetic, and the writing of the result's lists and dicts,
in one call (a control loop pays it on every solve)."""

import numpy as np

from libc.math cimport fabs, sqrt


cdef double largest_abs(const double* x, Py_ssize_t n, const double* by) noexcept:
    """max |x_i| (times ``by_i`` when given), 0 for none."""
    cdef double top = 0.0, a
    cdef Py_ssize_t i
    for i in range(n):
        a = fabs(x[i]) * by[i] if by != NULL else fabs(x[i])
        if a > top:
            top = a
    return top


def read(
    const double[:, ::1] first, const double[::1] inverse_units, const double[::1] part_units,
    move_gains, const double[:, ::1] second, const double[::1] z, int l, int q, int b,
    list names, const double[::1] normal_gains, const double[::1] cone_gains, const unsigned char[::1] bonded,
    const double[::1] torque_gains, double length_scale, double round_off,
):
    """``(parts, contacts, torques, eps)`` of ``z = (y, y0, t0, w)``: the first product's rows as a list
    (``t``, load, active, preload [, Δq, Δu]) with round-off set to 0, each contact's entry, the
    joint torques, and the force round-off ``eps`` [N]."""
    cdef Py_ssize_t rows = first.shape[0], cols = first.shape[1], k = len(names), i, j
    cdef Py_ssize_t per = 12, end = per * k
    if (z.shape[0], inverse_units.shape[0], part_units.shape[0], second.shape[1], second.shape[0]) != (
        cols, rows, rows, l, end + q
    ) or rows < 4 * l or 2 * b > cols or (normal_gains.shape[0], cone_gains.shape[0], bonded.shape[0]) != (k, k, k) \
            or torque_gains.shape[0] != q:
        raise ValueError("read-out: shapes disagree")
    cdef const double[::1] gains
    if move_gains is not None:
        gains = move_gains
        if gains.shape[0] != rows:
            raise ValueError("read-out: move gains' length")
    cdef double acc, eps, moves = 0.0, cut
    buffer = np.empty(rows)
    cdef double[::1] v = buffer
    for i in range(rows):
        acc = 0.0
        for j in range(cols):
            acc += first[i, j] * z[j]
        v[i] = acc
    eps = round_off * largest_abs(&v[0], rows, &inverse_units[0])
    if move_gains is not None:
        moves = round_off * largest_abs(&z[0], 2 * b, NULL)
    for i in range(rows):
        cut = eps * part_units[i]
        if move_gains is not None:
            cut = cut + moves * gains[i]
        if fabs(v[i]) <= cut:
            v[i] = 0.0
    # the second product on the clean t
    out = np.empty(end + q)
    cdef double[::1] u = out
    for i in range(end + q):
        acc = 0.0
        for j in range(l):
            acc += second[i, j] * v[j]
        u[i] = acc
    torques = [0.0 if fabs(u[end + j]) <= eps * torque_gains[j] else u[end + j] for j in range(q)]
    contacts = []
    cdef double fn, mn, tx, ty, tz, tm, ft2, ft, margin, moment_eps = eps * length_scale
    cdef Py_ssize_t r
    for i in range(k):
        r = per * i
        fn, mn = u[r + 6], u[r + 7]
        tx, ty, tz, tm = u[r + 8], u[r + 9], u[r + 10], u[r + 11]
        ft2 = tx * tx + ty * ty + tz * tz
        ft = sqrt(ft2)
        if bonded[i]:
            reported = None
        else:
            margin = normal_gains[i] * fn - cone_gains[i] * sqrt(ft2 + tm * tm)
            reported = 0.0 if fabs(margin) <= eps else margin
        contacts.append(
            {
                "name": names[i],
                "force": [u[r], u[r + 1], u[r + 2]],
                "moment": [u[r + 3], u[r + 4], u[r + 5]],
                "normal_force": 0.0 if fabs(fn) <= eps else fn,
                "tangential_force": 0.0 if ft <= eps else ft,
                "normal_moment": 0.0 if fabs(mn) <= moment_eps else mn,
                "margin": reported,
            }
        )
    return buffer.tolist(), contacts, torques, eps
