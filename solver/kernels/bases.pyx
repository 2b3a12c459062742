# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The arithmetic of the active/preload decomposition: solver/subspaces/decomposition.py says what
it computes and why, tests/reference_decomposition.py is the same computation in numpy (the
tests' oracle)."""

include "dense.pxi"


cdef Mat unit_columns(Arena* ar, Mat m, double tol, double** norms) except *:
    """``m`` with unit-norm columns, and the norms used; a column of norm at most ``tol`` times the
    largest is set to zero (norm 1): scaling it up would promote round-off to a direction."""
    cdef int i, j
    cdef double top = 0.0, acc
    norms[0] = vector(ar, m.c)
    cdef double* d = norms[0]
    for j in range(m.c):
        acc = 0.0
        for i in range(m.r):
            acc += m.a[i * m.c + j] * m.a[i * m.c + j]
        d[j] = sqrt(acc)
        top = max(top, d[j])
    cdef Mat out = new(ar, m.r, m.c)
    for j in range(m.c):
        if d[j] <= tol * top:
            d[j] = 1.0
            for i in range(m.r):
                out.a[i * m.c + j] = 0.0
        else:
            for i in range(m.r):
                out.a[i * m.c + j] = m.a[i * m.c + j] / d[j]
    return out


cdef double* sign_flips(Arena* ar, Mat m) except NULL:
    """±1 per column of ``m``, making its largest entry (the first, on a tie) positive."""
    cdef double* flips = vector(ar, m.c)
    cdef int i, j
    cdef double best, top
    for j in range(m.c):
        best, top = -1.0, 0.0
        for i in range(m.r):
            if fabs(m.a[i * m.c + j]) > best:
                best, top = fabs(m.a[i * m.c + j]), m.a[i * m.c + j]
        flips[j] = -1.0 if top < 0.0 else 1.0
    return flips


cdef Mat signed(Arena* ar, Mat m) except *:
    """``m`` times its :func:`sign_flips`."""
    return scaled(ar, m, sign_flips(ar, m), False, False)


cdef Mat canonical(Arena* ar, Mat basis, object probe) except *:
    """An orthonormal basis of R(basis) that depends on the subspace alone: the Q factor of its
    projector applied to fixed directions ``probe(n, k)`` (solver/linalg.py, probe, says why)."""
    if basis.c < 2:  # a line is its unit vector up to sign: the caller fixes the sign
        return basis
    cdef Mat Q, p = from_array(ar, probe(basis.r, basis.c))
    cdef double* diagonal
    qr(ar, matmul(ar, basis, matmul(ar, transpose(ar, basis), p)), &Q, &diagonal)
    cdef int i, j
    for j in range(Q.c):
        if diagonal[j] < 0.0:
            for i in range(Q.r):
                Q.a[i * Q.c + j] = -Q.a[i * Q.c + j]
    return Q


cdef Mat k_weighted_pinv(Arena* ar, Mat G, Mat K, const double* sw, int keep, Mat* inverse) except *:
    """``K G^T (G K G^T)^+`` (l×6), the inverse cut at rank G (``keep``) in scaled wrench units; and
    in ``inverse`` that ``(G K G^T)^+`` itself, in physical units, entries within 1e-12 of its
    largest (in scaled units) set to 0."""
    cdef Mat kg = scaled(ar, matmul(ar, K, transpose(ar, G)), sw, False, True)
    cdef Mat V, M, kept = new(ar, 6, keep), weighted = new(ar, 6, keep)
    cdef double* w
    cdef double top = 0.0
    eigh(ar, matmul(ar, scaled(ar, G, sw, True, True), kg), &w, &V)
    cdef int i, c
    for c in range(keep):  # ascending eigenvalues: the largest ``keep`` are the last, largest first
        for i in range(6):
            kept.a[i * keep + c] = V.a[i * 6 + 5 - c]
            weighted.a[i * keep + c] = V.a[i * 6 + 5 - c] / w[5 - c]
    M = matmul(ar, weighted, transpose(ar, kept))
    for i in range(36):
        top = max(top, fabs(M.a[i]))
    inverse[0] = new(ar, 6, 6)
    for i in range(36):
        inverse[0].a[i] = 0.0 if fabs(M.a[i]) <= 1e-12 * top else M.a[i] / (sw[i // 6] * sw[i % 6])
    return scaled(ar, matmul(ar, kg, M), sw, False, True)


cdef Mat negated(Arena* ar, Mat m) except *:
    cdef Mat out = new(ar, m.r, m.c)
    cdef int i
    for i in range(m.r * m.c):
        out.a[i] = -m.a[i]
    return out


cdef int joint_fiber(Arena* ar, Mat G, Mat J, Mat K, Mat GK, const double* s, int e, object probe,
                     Mat* N, Mat* X) except -1:
    """``(N, X)``: an orthonormal basis of the joint motions that change no contact force, and the
    object's motion along each (docs/method.md, the fiber).

    ``M = (I − G_K^+ G) K J`` maps ``Δq`` to ``Δt`` with ``Δu`` from equilibrium; its range is R(E),
    so its null space has dimension ``r = q − e``, taken as the last ``r`` right singular vectors
    (rows in scaled units: moments divided by L), then made canonical (a basis of the subspace
    alone, each column's largest entry positive). Along them ``J N = G^T X``: the object follows
    the hand rigidly, ``X`` the least-squares solution (no free-motion part)."""
    cdef int l = J.r, q = J.c, i
    if q == e:  # every joint motion changes the forces (the paper's examples)
        N[0], X[0] = new(ar, q, 0), new(ar, 6, 0)
        return 0
    cdef Mat KJ = matmul(ar, K, J)
    cdef Mat M = matmul(ar, GK, matmul(ar, G, KJ))
    for i in range(l * q):
        M.a[i] = KJ.a[i] - M.a[i]
    cdef Mat U, Vt
    cdef double* sv
    svd(ar, scaled(ar, M, s, True, True), &U, &sv, &Vt)
    N[0] = signed(ar, canonical(ar, transpose(ar, row_block(ar, Vt, e, q)), probe))
    X[0] = lstsq(ar, transpose(ar, G), matmul(ar, J, N[0]))
    return 0


cdef Mat minus(Arena* ar, Mat a, Mat b) except *:
    """``a − b`` (the same shapes)."""
    cdef Mat out = new(ar, a.r, a.c)
    cdef int i
    for i in range(a.r * a.c):
        out.a[i] = a.a[i] - b.a[i]
    return out


cdef tuple _decompose(Arena* ar, object G_, object J_, object K_, object unit_scale, double L, double tol, object probe):
    cdef Mat G = from_array(ar, G_), J = from_array(ar, J_), K = from_array(ar, K_)
    cdef int l = J.r, q = J.c, r, h, p, e, i, j
    # the loops read without bounds checks: the shapes must agree
    if (G.r, G.c, K.r, K.c, len(unit_scale)) != (6, l, l, l, l):
        raise ValueError(f"G {G.r}×{G.c}, J {l}×{q}, K {K.r}×{K.c}, unit scale {len(unit_scale)}: shapes disagree")
    cdef double* s = vector_of(ar, unit_scale)
    cdef double sw[6]
    sw[:] = [1.0, 1.0, 1.0, L, L, L]
    cdef Mat U, Vt, blocks[3]
    cdef double* sv

    svd(ar, scaled(ar, scaled(ar, G, sw, True, True), s, False, False), &U, &sv, &Vt)
    r = rank(sv, min(6, l), tol, True)
    cdef Mat range_G = column_block(ar, U, 0, r), free = column_block(ar, U, r, 6)
    cdef Mat A_s = transpose(ar, row_block(ar, Vt, r, l))
    h = l - r

    # Proposition 2: N(G) ∩ N(J^T), both bases orthonormal
    cdef double* norms
    cdef Mat C_s = null_space(ar, transpose(ar, unit_columns(ar, scaled(ar, J, s, True, False), tol, &norms)), tol, True)
    blocks[0], blocks[1] = A_s, negated(ar, C_s)
    cdef Mat B0 = null_space(ar, side_by_side(ar, blocks, 2), tol, True)
    cdef Mat P_s = signed(ar, canonical(ar, range_space(ar, matmul(ar, A_s, row_block(ar, B0, 0, h)), tol, False), probe))
    p = P_s.c
    e = h - p

    # Proposition 1, eq. 10, in scaled rows with unit columns; e = h − p leading directions of A B1
    cdef double *dq, *du
    blocks[0] = A_s
    blocks[1] = unit_columns(ar, scaled(ar, negated(ar, matmul(ar, K, J)), s, True, True), tol, &dq)
    blocks[2] = unit_columns(ar, scaled(ar, matmul(ar, K, scaled(ar, transpose(ar, G), sw, False, True)), s, True, True), tol, &du)
    cdef Mat B = null_space(ar, side_by_side(ar, blocks, 3), tol, True)
    cdef double* d = vector(ar, B.r)
    for i in range(B.r):
        d[i] = 1.0 if i < h else (dq[i - h] if i < h + q else du[i - h - q])
    B = scaled(ar, B, d, True, True)
    svd(ar, matmul(ar, A_s, row_block(ar, B, 0, h)), &U, &sv, &Vt)
    if e > min(U.r, Vt.r):  # N(Q) too small for E: the two rank decisions disagree
        raise np.linalg.LinAlgError(f"rank decisions disagree: e = {e}, but N(Q) has {Vt.r} directions")
    U = column_block(ar, U, 0, e)
    cdef double* flips = sign_flips(ar, U)
    cdef Mat E_s = scaled(ar, U, flips, False, False)
    cdef Mat lift = new(ar, Vt.c, e)  # coefficients in N(Q) giving each column of E~: A B1 lift = E~
    for i in range(Vt.c):
        for j in range(e):
            lift.a[i * e + j] = Vt.a[j * Vt.c + i] / sv[j] * flips[j]
    cdef Mat unresisted = scaled(ar, canonical(ar, free, probe), sw, True, True)
    cdef Mat inverse, fiber, fiber_to_object, along
    cdef Mat GK = k_weighted_pinv(ar, G, K, sw, r, &inverse)
    cdef Mat to_joints = matmul(ar, row_block(ar, B, h, h + q), lift)
    cdef Mat to_object = scaled(ar, matmul(ar, row_block(ar, B, h + q, B.r), lift), sw, True, True)
    joint_fiber(ar, G, J, K, GK, s, e, probe, &fiber, &fiber_to_object)
    if fiber.c:  # the least-norm Δq: the maps' part along the fiber moves no force
        along = matmul(ar, transpose(ar, fiber), to_joints)
        to_joints = minus(ar, to_joints, matmul(ar, fiber, along))
        to_object = minus(ar, to_object, matmul(ar, fiber_to_object, along))
    cdef double top
    for j in range(unresisted.c):
        top = 0.0
        for i in range(6):
            top = max(top, fabs(unresisted.a[i * unresisted.c + j]))
        for i in range(6):
            unresisted.a[i * unresisted.c + j] = unresisted.a[i * unresisted.c + j] / top
    return (
        r,
        to_array(scaled(ar, A_s, s, True, False)),
        to_array(scaled(ar, E_s, s, True, False)),
        to_array(scaled(ar, P_s, s, True, False)),
        to_array(GK),
        to_array(to_joints),
        to_array(to_object),
        to_array(unresisted),
        to_array(range_G),
        to_array(inverse),
        to_array(fiber),
        to_array(fiber_to_object),
    )


def decompose(G, J, K, unit_scale, double L, double tol, probe):
    """The decomposition of a grasp's ``G`` (6×l), ``J`` (l×q) and ``K`` (l×l).

    ``unit_scale`` (l,): 1 on force components, L on moment ones; ``tol``: the rank tolerance;
    ``probe(n, k)``: the fixed directions that make a basis canonical. Returns ``(rank_G, A, E, P,
    GK_pinv, active_to_joints, active_to_object, unresisted, range_G, GKGt_pinv, fiber,
    fiber_to_object)`` in physical units (``GKGt_pinv``: ``(G K G^T)^+``, cut at rank G in scaled
    wrench units; the ``Δq`` maps the least-norm ones, orthogonal to the fiber).
    """
    cdef Arena ar
    ar.blocks, ar.n, ar.cap = NULL, 0, 0
    try:
        return _decompose(&ar, G, J, K, unit_scale, L, tol, probe)
    finally:
        release(&ar)
