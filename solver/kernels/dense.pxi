# Dense matrices the kernels share: row-major C buffers from an arena freed in one go, and the
# BLAS and LAPACK routines scipy links (its OpenBLAS), each the one numpy's wrapper calls for the
# same job (gemm; gesdd with jobz 'A', syevd on the lower triangle, geqrf + orgqr, gelsd, on a
# column-major copy; optimal workspace), so that a kernel computes what the numpy formulations in
# tests/reference_*.py compute, to round-off. At a grasp's size a numpy call's wrapper costs as
# much as its arithmetic; here only LAPACK's own time is left. Included textually by the kernels
# that factorise (bases.pyx): Cython cannot cimport across this repository's package mapping.

import numpy as np

from libc.math cimport fabs, isfinite, sqrt
from libc.stdlib cimport free, malloc, realloc
from libc.string cimport memcpy, memset
from scipy.linalg.cython_blas cimport dgemm
from scipy.linalg.cython_lapack cimport dgelsd, dgeqrf, dgesdd, dorgqr, dsyevd


cdef struct Mat:
    double* a  # row-major: entry (i, j) at a[i * c + j]
    int r
    int c


cdef struct Arena:
    void** blocks
    int n
    int cap


cdef void* grab(Arena* ar, size_t nbytes) except NULL:
    """A block of ``nbytes`` that lives until :func:`release`."""
    cdef void** grown
    if ar.n == ar.cap:
        grown = <void**>realloc(ar.blocks, (2 * ar.cap + 32) * sizeof(void*))
        if grown == NULL:
            raise MemoryError()
        ar.blocks, ar.cap = grown, 2 * ar.cap + 32
    cdef void* p = malloc(nbytes if nbytes else 8)
    if p == NULL:
        raise MemoryError()
    ar.blocks[ar.n] = p
    ar.n += 1
    return p


cdef void release(Arena* ar) noexcept:
    cdef int i
    for i in range(ar.n):
        free(ar.blocks[i])
    free(ar.blocks)
    ar.blocks, ar.n, ar.cap = NULL, 0, 0


cdef double* vector(Arena* ar, int n) except NULL:
    return <double*>grab(ar, <size_t>n * sizeof(double))


cdef Mat new(Arena* ar, int r, int c) except *:
    cdef Mat m
    m.a, m.r, m.c = vector(ar, r * c), r, c
    return m


cdef Mat zeros(Arena* ar, int r, int c) except *:
    cdef Mat m = new(ar, r, c)
    memset(m.a, 0, <size_t>r * c * sizeof(double))
    return m


cdef Mat identity(Arena* ar, int n) except *:
    cdef Mat m = zeros(ar, n, n)
    cdef int i
    for i in range(n):
        m.a[i * n + i] = 1.0
    return m


cdef Mat from_array(Arena* ar, object x) except *:
    """A copy of a 2-D float64 array."""
    cdef const double[:, ::1] v = np.ascontiguousarray(x, dtype=np.float64)
    cdef Mat m = new(ar, v.shape[0], v.shape[1])
    cdef int i, j
    for i in range(m.r):
        for j in range(m.c):
            m.a[i * m.c + j] = v[i, j]
    return m


cdef double* vector_of(Arena* ar, object x) except NULL:
    """A copy of a 1-D float64 array."""
    cdef const double[::1] v = np.ascontiguousarray(x, dtype=np.float64)
    cdef double* out = vector(ar, v.shape[0])
    cdef int i
    for i in range(v.shape[0]):
        out[i] = v[i]
    return out


cdef object to_array(Mat m):
    """A new numpy array holding ``m``."""
    out = np.empty((m.r, m.c))
    cdef double[:, ::1] v = out
    if m.r and m.c:
        memcpy(&v[0, 0], m.a, <size_t>m.r * m.c * sizeof(double))
    return out


cdef Mat transpose(Arena* ar, Mat m) except *:
    cdef Mat out = new(ar, m.c, m.r)
    cdef int i, j
    for i in range(m.r):
        for j in range(m.c):
            out.a[j * m.r + i] = m.a[i * m.c + j]
    return out


cdef Mat row_block(Arena* ar, Mat m, int start, int stop) except *:
    """Rows ``start:stop``."""
    cdef Mat out = new(ar, stop - start, m.c)
    if stop > start:
        memcpy(out.a, m.a + start * m.c, <size_t>(stop - start) * m.c * sizeof(double))
    return out


cdef Mat column_block(Arena* ar, Mat m, int start, int stop) except *:
    """Columns ``start:stop``."""
    cdef Mat out = new(ar, m.r, stop - start)
    cdef int i, j
    for i in range(m.r):
        for j in range(start, stop):
            out.a[i * out.c + j - start] = m.a[i * m.c + j]
    return out


cdef Mat side_by_side(Arena* ar, Mat* blocks, int count) except *:
    """The blocks (the same number of rows each) as one matrix."""
    cdef int width = 0, at = 0, b, i, j
    for b in range(count):
        width += blocks[b].c
    cdef Mat out = new(ar, blocks[0].r, width)
    for b in range(count):
        for i in range(out.r):
            for j in range(blocks[b].c):
                out.a[i * width + at + j] = blocks[b].a[i * blocks[b].c + j]
        at += blocks[b].c
    return out


cdef Mat scaled(Arena* ar, Mat m, const double* by, bint by_rows, bint divide) except *:
    """``m`` with each row (or column) i times ``by[i]``, or divided by it."""
    cdef Mat out = new(ar, m.r, m.c)
    cdef int i, j
    cdef double x
    for i in range(m.r):
        for j in range(m.c):
            x = by[i] if by_rows else by[j]
            out.a[i * m.c + j] = m.a[i * m.c + j] / x if divide else m.a[i * m.c + j] * x
    return out


cdef Mat matmul(Arena* ar, Mat a, Mat b) except *:
    """``a @ b``. Row-major ``C = A B`` is column-major ``C^T = B^T A^T``: one gemm on the buffers
    as they are, as numpy's matmul calls it."""
    if a.c != b.r:
        raise ValueError(f"matmul: shapes ({a.r}, {a.c}) and ({b.r}, {b.c}) do not align")
    cdef Mat out = zeros(ar, a.r, b.c)
    cdef int m = a.r, k = a.c, n = b.c
    cdef double one = 1.0, zero = 0.0
    if m and n and k:
        dgemm(b"N", b"N", &n, &m, &k, &one, b.a, &n, a.a, &k, &zero, out.a, &n)
    return out


cdef int svd(Arena* ar, Mat m, Mat* U, double** s, Mat* Vt) except -1:
    """The full SVD ``U diag(s) V^T`` of m (r×c), as ``np.linalg.svd`` computes it; s descending."""
    cdef int r = m.r, c = m.c, k = min(m.r, m.c), info = 0, lwork = -1
    cdef double query = 0.0
    if r == 0 or c == 0:
        U[0], s[0], Vt[0] = identity(ar, r), vector(ar, 0), identity(ar, c)
        return 0
    cdef Mat f = transpose(ar, m)  # the column-major copy gesdd overwrites
    cdef Mat u = new(ar, r, r), vt = new(ar, c, c)  # column-major results
    s[0] = vector(ar, k)
    cdef int* iwork = <int*>grab(ar, 8 * k * sizeof(int))
    dgesdd(b"A", &r, &c, f.a, &r, s[0], u.a, &r, vt.a, &c, &query, &lwork, iwork, &info)
    lwork = max(<int>query, 1)
    cdef double* work = vector(ar, lwork)
    dgesdd(b"A", &r, &c, f.a, &r, s[0], u.a, &r, vt.a, &c, work, &lwork, iwork, &info)
    cdef int i
    for i in range(k):
        if not isfinite(s[0][i]):
            info = 1
    if info != 0:
        raise np.linalg.LinAlgError("SVD did not converge")
    U[0], Vt[0] = transpose(ar, u), transpose(ar, vt)
    return 0


cdef int rank(const double* s, int k, double tol, bint relative) noexcept:
    """How many of the singular values ``s`` (descending) exceed ``tol`` (times the largest, when
    relative)."""
    if k == 0:
        return 0
    cdef double cut = tol * s[0] if relative else tol
    cdef int i, n = 0
    for i in range(k):
        if s[i] > cut:
            n += 1
    return n


cdef Mat null_space(Arena* ar, Mat m, double tol, bint relative) except *:
    """Orthonormal basis (columns) of N(m)."""
    cdef Mat U, Vt
    cdef double* s
    svd(ar, m, &U, &s, &Vt)
    return transpose(ar, row_block(ar, Vt, rank(s, min(m.r, m.c), tol, relative), m.c))


cdef Mat range_space(Arena* ar, Mat m, double tol, bint relative) except *:
    """Orthonormal basis (columns) of R(m)."""
    cdef Mat U, Vt
    cdef double* s
    svd(ar, m, &U, &s, &Vt)
    return column_block(ar, U, 0, rank(s, min(m.r, m.c), tol, relative))


cdef int eigh(Arena* ar, Mat m, double** w, Mat* V) except -1:
    """Eigenvalues (ascending) and eigenvectors (columns) of a symmetric matrix, as
    ``np.linalg.eigh`` computes them (syevd on the lower triangle of a column-major copy)."""
    cdef int n = m.r, info = 0, lwork = -1, liwork = -1, iquery = 0
    cdef double query = 0.0
    w[0] = vector(ar, n)
    if n == 0:
        V[0] = new(ar, 0, 0)
        return 0
    cdef Mat f = transpose(ar, m)
    dsyevd(b"V", b"L", &n, f.a, &n, w[0], &query, &lwork, &iquery, &liwork, &info)
    lwork, liwork = max(<int>query, 1), max(iquery, 1)
    cdef double* work = vector(ar, lwork)
    cdef int* iwork = <int*>grab(ar, liwork * sizeof(int))
    dsyevd(b"V", b"L", &n, f.a, &n, w[0], work, &lwork, iwork, &liwork, &info)
    if info != 0:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    V[0] = transpose(ar, f)
    return 0


cdef int qr(Arena* ar, Mat m, Mat* Q, double** diagonal) except -1:
    """The reduced QR of m (r×c, r ≥ c) as ``np.linalg.qr``: Q (r×c) and the diagonal of R."""
    cdef int r = m.r, c = m.c, info = 0, lwork = -1, i
    cdef double query = 0.0
    cdef Mat f = transpose(ar, m)
    cdef double* tau = vector(ar, c)
    dgeqrf(&r, &c, f.a, &r, tau, &query, &lwork, &info)
    lwork = max(<int>query, 1)
    cdef double* work = vector(ar, lwork)
    dgeqrf(&r, &c, f.a, &r, tau, work, &lwork, &info)
    diagonal[0] = vector(ar, c)
    for i in range(c):
        diagonal[0][i] = f.a[i * r + i]
    lwork = -1
    dorgqr(&r, &c, &c, f.a, &r, tau, &query, &lwork, &info)
    lwork = max(<int>query, 1)
    work = vector(ar, lwork)
    dorgqr(&r, &c, &c, f.a, &r, tau, work, &lwork, &info)
    Q[0] = transpose(ar, f)
    return 0


cdef Mat lstsq(Arena* ar, Mat a, Mat b) except *:
    """The least-norm least-squares ``X`` (c×k) of ``a X ≈ b`` (a r×c, b r×k), as
    ``np.linalg.lstsq(a, b, rcond=None)`` computes it: gelsd, singular values below
    ``eps · max(r, c)`` of the largest taken as zero."""
    if a.r != b.r:
        raise ValueError(f"lstsq: shapes ({a.r}, {a.c}) and ({b.r}, {b.c}) do not align")
    cdef int m = a.r, n = a.c, nrhs = b.c, ldb = max(1, max(m, n)), found = 0, info = 0, lwork = -1
    cdef int iquery = 0, liwork, i, j
    cdef double rcond = 2.220446049250313e-16 * max(m, n), query = 0.0
    cdef Mat X = zeros(ar, n, nrhs)
    if m == 0 or n == 0 or nrhs == 0:
        return X
    cdef Mat f = transpose(ar, a)  # the column-major copy gelsd overwrites
    cdef double* rhs = vector(ar, ldb * nrhs)  # column-major, ldb rows
    for j in range(nrhs):
        for i in range(ldb):
            rhs[j * ldb + i] = b.a[i * nrhs + j] if i < m else 0.0
    cdef double* s = vector(ar, min(m, n))
    dgelsd(&m, &n, &nrhs, f.a, &m, rhs, &ldb, s, &rcond, &found, &query, &lwork, &iquery, &info)
    lwork, liwork = max(<int>query, 1), max(iquery, 1)
    cdef double* work = vector(ar, lwork)
    cdef int* iwork = <int*>grab(ar, liwork * sizeof(int))
    dgelsd(&m, &n, &nrhs, f.a, &m, rhs, &ldb, s, &rcond, &found, work, &lwork, iwork, &info)
    if info != 0:
        raise np.linalg.LinAlgError("SVD did not converge in Linear Least Squares")
    for i in range(n):
        for j in range(nrhs):
            X.a[i * nrhs + j] = rhs[j * ldb + i]
    return X
