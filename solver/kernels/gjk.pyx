# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The arithmetic of ``G``, ``J`` and ``K``: solver/kinematics/matrices.py states the conventions
(selections, the tangent rule, displacements), tests/reference_matrices.py is the same computation
in numpy (the tests' oracle).

Products are written out, not left to BLAS: a fused multiply-add leaves ~1e-19 where
``(c_i − p) × n`` cancels exactly (a normal through ``p``), and such a round-off arm would set
the length scale. The build turns contraction off (``-ffp-contract=off``) for the same reason.
"""

import numpy as np

from libc.math cimport fabs, sqrt
from scipy.linalg.cython_lapack cimport dlauu2, dpotf2, dtrti2

cdef int same(Py_ssize_t got, Py_ssize_t wanted, str what) except -1:
    """The arrays' shapes agree (the loops read without bounds checks)."""
    if got != wanted:
        raise ValueError(f"{what}: {got}, expected {wanted}")
    return 0


cdef Py_ssize_t components(const int[::1] forces, const int[::1] moments, Py_ssize_t k) except -1:
    """``l``: the components of ``t`` of ``k`` contacts transmitting ``forces`` and ``moments``
    (records.Transmits: 1 or 3 forces, 0, 1 or 3 moments each)."""
    cdef Py_ssize_t i, l = 0
    same(forces.shape[0], k, "forces"), same(moments.shape[0], k, "moments")
    for i in range(k):
        if forces[i] not in (1, 3) or moments[i] not in (0, 1, 3):
            raise ValueError(f"contact {i} transmits {forces[i]} forces and {moments[i]} moments")
        l += forces[i] + moments[i]
    return l


cdef inline void cross(const double* a, const double* b, double* out) noexcept:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


def wrench_map(transmits, const double[:, ::1] normals):
    """(6k, l): the block-diagonal ``S_i``, each contact's world ``(f, m)`` from its block of ``t``
    (``transmits``: a records.Transmits; one force or moment is the one along the normal)."""
    cdef const int[::1] forces = transmits.forces, moments = transmits.moments
    cdef Py_ssize_t k = normals.shape[0], i, j, a, at = 0
    same(normals.shape[1], 3, "normals' columns")
    out = np.zeros((6 * k, components(forces, moments, k)))
    cdef double[:, ::1] s = out
    for i in range(k):
        for a in range(2):  # the force's rows, then the moment's
            if (forces[i] if a == 0 else moments[i]) == 1:
                for j in range(3):
                    s[6 * i + 3 * a + j, at] = normals[i, j]
                at += 1
            elif (forces[i] if a == 0 else moments[i]) == 3:
                for j in range(3):
                    s[6 * i + 3 * a + j, at + j] = 1.0
                at += 3
    return out


def grasp_matrix(const double[:, ::1] positions, const double[::1] reference, const double[:, ::1] selections):
    """``G`` (6×l): column by column, a contact's force ``f`` gives ``(f, (c_i − p) × f)`` and its
    moment ``m`` gives ``(0, m)``; ``positions`` (k, 3) [m], ``selections`` the (6k, l) wrench map."""
    cdef Py_ssize_t k = positions.shape[0], l = selections.shape[1], i, j, col
    cdef double arm[3]
    cdef double f[3]
    cdef double moment[3]
    same(positions.shape[1], 3, "positions' columns"), same(reference.shape[0], 3, "reference point")
    same(selections.shape[0], 6 * k, "wrench map rows")
    out = np.zeros((6, l))
    cdef double[:, ::1] G = out
    for i in range(k):
        for j in range(3):
            arm[j] = positions[i, j] - reference[j]
        for col in range(l):
            for j in range(3):
                f[j] = selections[6 * i + j, col]
            cross(arm, f, moment)
            for j in range(3):
                G[j, col] += f[j]
                G[3 + j, col] += selections[6 * i + 3 + j, col] + moment[j]
    return out


def link_point_jacobians(
    const double[:, ::1] positions, const double[:, ::1] axes, const double[:, ::1] origins,
    const unsigned char[::1] revolute, const unsigned char[:, ::1] on_path,
):
    """(k, 6, q): each contact's ``D_i``, the (linear [m], angular [rad]) displacement of its link
    point per joint on its path: ``(s × (c − o), s)`` for a revolute joint, ``(s, 0)`` for a
    prismatic one."""
    cdef Py_ssize_t k = positions.shape[0], q = axes.shape[0], i, j, r
    cdef double arm[3]
    cdef double lin[3]
    same(positions.shape[1], 3, "positions' columns"), same(axes.shape[1], 3, "axes' columns")
    same(origins.shape[0], q, "origins"), same(origins.shape[1], 3, "origins' columns")
    same(revolute.shape[0], q, "joint types"), same(on_path.shape[0], k, "paths"), same(on_path.shape[1], q, "paths")
    out = np.zeros((k, 6, q))
    cdef double[:, :, ::1] d = out
    for i in range(k):
        for j in range(q):
            if not on_path[i, j]:
                continue
            if revolute[j]:
                for r in range(3):
                    arm[r] = positions[i, r] - origins[j, r]
                cross(&axes[j, 0], arm, lin)
                for r in range(3):
                    d[i, r, j] = lin[r]
                    d[i, 3 + r, j] = axes[j, r]
            else:
                for r in range(3):
                    d[i, r, j] = axes[j, r]
    return out


def hand_jacobian(transmits, const double[:, ::1] normals, const double[:, :, ::1] d):
    """``J`` (l×q) from the link points' displacements ``d`` (k, 6, q): ``J_i = S_i^T D_i``, the rows
    a contact transmits (``transmits``: a records.Transmits)."""
    cdef const int[::1] forces = transmits.forces, moments = transmits.moments
    cdef Py_ssize_t k = normals.shape[0], q = d.shape[2], i, j, r, a, n, at = 0
    same(normals.shape[1], 3, "normals' columns")
    same(d.shape[0], k, "displacements"), same(d.shape[1], 6, "displacements' rows")
    out = np.zeros((components(forces, moments, k), q))
    cdef double[:, ::1] J = out
    for i in range(k):
        for a in range(2):  # the linear displacement's rows, then the angular one's
            n = forces[i] if a == 0 else moments[i]
            for j in range(q):
                if n == 1:  # n · (the displacement)
                    J[at, j] = (normals[i, 0] * d[i, 3 * a, j] + normals[i, 1] * d[i, 3 * a + 1, j]
                                + normals[i, 2] * d[i, 3 * a + 2, j])
                elif n == 3:
                    for r in range(3):
                        J[at + r, j] = d[i, 3 * a + r, j]
            at += n
    return out


def compliance(const double[::1] structural, const double[:, ::1] J, const double[::1] servo):
    """``C_s + J C_q J^T`` (l×l) [m/N, rad/(N·m)]: the structural compliances (diagonal) plus the
    servos' (``servo``, 1 / stiffness per joint) seen at the contacts."""
    cdef Py_ssize_t l = J.shape[0], q = J.shape[1], a, b, j
    cdef double acc
    same(structural.shape[0], l, "structural compliances"), same(servo.shape[0], q, "servo compliances")
    out = np.empty((l, l))
    cdef double[:, ::1] C = out
    for a in range(l):
        for b in range(a, l):
            acc = 0.0
            for j in range(q):
                acc += J[a, j] * servo[j] * J[b, j]
            C[a, b] = acc
            C[b, a] = acc
        C[a, a] += structural[a]
    return out


def inverse_spd(const double[:, ::1] m):
    """The inverse of a symmetric positive definite matrix, by its Cholesky factor; raises
    LinAlgError when it is not positive definite.

    LAPACK's unblocked steps (potf2, then potri's trti2 and lauu2): OpenBLAS's own blocked potrf
    and potri wake its thread pool at any size, and on a busy machine the threads only contend (two
    processes inverting at once ran slower together than one alone). At the sizes of grasps the
    blocked forms gain nothing.
    """
    cdef int n = m.shape[0], info = 0, i, j
    same(m.shape[1], n, "columns of a square matrix")
    out = np.array(m, dtype=np.float64, order="C", copy=True)
    if n == 0:
        return out
    cdef double[:, ::1] a = out
    # the C buffer read column-major is m^T = m: its upper triangle is m's lower one
    dpotf2(b"U", &n, &a[0, 0], &n, &info)
    if info != 0:
        raise np.linalg.LinAlgError("Matrix is not positive definite")
    dtrti2(b"U", b"N", &n, &a[0, 0], &n, &info)  # U^{-1}
    if info == 0:
        dlauu2(b"U", &n, &a[0, 0], &n, &info)  # U^{-1} U^{-T}
    if info != 0:
        raise np.linalg.LinAlgError("Singular matrix")
    for i in range(n):  # lauu2 wrote the column-major upper triangle: C's lower one; mirror it
        for j in range(i + 1, n):
            a[i, j] = a[j, i]
    return out


def tangent_bases(const double[:, ::1] normals):
    """(k, 2, 3): the tangents ``(o1, o2)`` of unit normals (k, 3): ``o1 = unit(n × e)`` with ``e``
    the world axis least aligned with ``n`` (the first such axis on a tie), ``o2 = n × o1``."""
    cdef Py_ssize_t k = normals.shape[0], i, j, least
    cdef double axis[3]
    cdef double o1[3]
    cdef double o2[3]
    cdef double norm
    same(normals.shape[1], 3, "normals' columns")
    out = np.empty((k, 2, 3))
    cdef double[:, :, ::1] t = out
    for i in range(k):
        least = 0
        for j in range(1, 3):
            if fabs(normals[i, j]) < fabs(normals[i, least]):
                least = j
        axis[0] = axis[1] = axis[2] = 0.0
        axis[least] = 1.0
        cross(&normals[i, 0], axis, o1)
        norm = sqrt(o1[0] * o1[0] + o1[1] * o1[1] + o1[2] * o1[2])
        for j in range(3):
            o1[j] = o1[j] / norm
        cross(&normals[i, 0], o1, o2)
        for j in range(3):
            t[i, 0, j] = o1[j]
            t[i, 1, j] = o2[j]
    return out


def length_scale(const double[:, ::1] G, const unsigned char[::1] is_moment, const double[:, ::1] compliance):
    """L [m]: the larger of the longest moment arm in ``G`` (a force column's moment rows) and, when
    some component is a moment, ``sqrt(mean c_linear / mean c_angular)`` of the compliance's
    diagonal; 1 when neither is defined."""
    cdef Py_ssize_t l = G.shape[1], j
    cdef double top = 0.0, arm, linear = 0.0, angular = 0.0
    cdef int forces = 0, moments = 0
    same(G.shape[0], 6, "rows of G"), same(is_moment.shape[0], l, "moment mask")
    same(compliance.shape[0], l, "compliance"), same(compliance.shape[1], l, "compliance")
    for j in range(l):
        if is_moment[j]:
            moments += 1
            angular += compliance[j, j]
        else:
            forces += 1
            linear += compliance[j, j]
            arm = sqrt(G[3, j] * G[3, j] + G[4, j] * G[4, j] + G[5, j] * G[5, j])
            top = max(top, arm)
    if moments and forces:
        top = max(top, sqrt((linear / forces) / (angular / moments)))
    return top if top > 0.0 else 1.0


def facing_away(const double[:, ::1] positions, const double[:, ::1] normals, const double[::1] reference,
                double away):
    """The contacts (indices, ascending) whose normal points away from the object as seen from
    both the ``reference`` point and the contacts' centroid: every one of the two that is not at
    the contact itself (within 1e-9 of the grasp's size, the largest coordinate from the reference)
    sees the cosine between the normal and the direction to it below ``away``, and one at least
    does (solver/kinematics/plausibility.py says why two)."""
    cdef Py_ssize_t k = positions.shape[0], i, j, a
    cdef double inside[2][3]
    cdef double towards[3]
    cdef double size = 0.0, length, dot
    cdef bint seen_any, all_away
    same(positions.shape[1], 3, "positions' columns"), same(normals.shape[0], k, "normals")
    same(normals.shape[1], 3, "normals' columns"), same(reference.shape[0], 3, "reference point")
    out = []
    if k == 0:
        return out
    for j in range(3):
        inside[0][j] = reference[j]
        inside[1][j] = 0.0
        for i in range(k):
            inside[1][j] += positions[i, j]
        inside[1][j] = inside[1][j] / k
    for i in range(k):
        for j in range(3):
            size = max(size, fabs(positions[i, j] - reference[j]))
    size = max(size, 1e-300)
    for i in range(k):
        seen_any, all_away = False, True
        for a in range(2):
            for j in range(3):
                towards[j] = inside[a][j] - positions[i, j]
            length = sqrt(towards[0] * towards[0] + towards[1] * towards[1] + towards[2] * towards[2])
            if length <= 1e-9 * size:  # an estimate at the contact itself says nothing
                continue
            seen_any = True
            dot = towards[0] * normals[i, 0] + towards[1] * normals[i, 1] + towards[2] * normals[i, 2]
            if not dot / length < away:
                all_away = False
        if seen_any and all_away:
            out.append(i)
    return out
