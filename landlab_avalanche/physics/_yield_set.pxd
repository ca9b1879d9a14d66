# The yield set of physics.yield_set for the compiled kernels: projection onto it and its support point.
#
# The set is spectral (it depends on a tensor's eigenvalues only, symmetric under k1 <-> k2) and convex; it is
# given by the table of physics.yield_set.yield_set_table: n vertices (k1, k2), k1 >= k2, of the half of its
# boundary below the diagonal, counter-clockwise about (1, 1) from the isotropic-extension point (k[0] = k[1])
# to the isotropic-compression point (k[2n-2] = k[2n-1]), with (1, 1) strictly inside.  Every search below is a
# binary search over the table: O(log n), no allocation, no Python objects.
#
# Tensors are (xx, yy, xy) in an orthonormal frame; the norm is Frobenius (|K|^2 = K_xx^2 + K_yy^2 + 2 K_xy^2) and
# the pairing K : D = K_xx D_xx + K_yy D_yy + 2 K_xy D_xy.  A pair of eigenvalues (k1, k2) is (-), like K.
cimport cython
from libc.math cimport sqrt


cdef extern from *:
    """
    #define LANDLAB_AVALANCHE_YIELD_SET_BAND 1e-13
    """
    #: Distance (in K, -) outside an edge of the table within which a point counts as inside (returned
    #: unchanged): it keeps the round-off of a recomposed projection from moving it again (idempotence).
    const double YIELD_SET_BAND "LANDLAB_AVALANCHE_YIELD_SET_BAND"


cdef struct YieldSet:
    const double* k      # the table's vertices, (n, 2) row-major: k[2*i], k[2*i+1]
    Py_ssize_t n


cdef inline YieldSet yield_set_of(const double[:, ::1] table):
    """The YieldSet viewing ``table`` (its buffer must outlive every use of the struct)."""
    cdef YieldSet s
    if table is None or table.shape[1] != 2 or table.shape[0] < 3:
        raise ValueError("table: must be a C-contiguous float64 array of shape (n, 2) with n >= 3 "
                         "(physics.yield_set.yield_set_table)")
    s.k = &table[0, 0]
    s.n = table.shape[0]
    return s


@cython.boundscheck(False)
@cython.wraparound(False)
@cython.cdivision(True)
cdef inline bint inside_half(const YieldSet* s, double a, double b) noexcept nogil:
    """Whether (a, b), a >= b, lies in the set (its boundary and YIELD_SET_BAND outside it included).

    The vertices' polar angles about (1, 1) increase along the table over exactly pi, so the sign of the cross
    product of a vertex's direction with (a - 1, b - 1) is monotone: a binary search brackets the ray of (a, b)
    between vertices lo and lo + 1 without any angle, and (a, b) is inside iff it is left of that edge.
    """
    cdef const double* k = s.k
    cdef Py_ssize_t lo = 0, hi, mid, length = s.n - 1, half
    cdef double qa = a - 1.0, qb = b - 1.0, tx, ty
    while length > 1:  # the last vertex lo in [0, n - 2] at or before the ray (branch-free body)
        half = length >> 1
        mid = lo + half
        lo = mid if (k[2 * mid] - 1.0) * qb - (k[2 * mid + 1] - 1.0) * qa >= 0.0 else lo
        length -= half
    hi = lo + 1
    tx = k[2 * hi] - k[2 * lo]
    ty = k[2 * hi + 1] - k[2 * lo + 1]
    # cross(t, p - v_lo) = |t| x (signed distance of p, > 0 inside); |tx| + |ty| >= |t| makes the band at most
    # sqrt(2) YIELD_SET_BAND.
    return tx * (b - k[2 * lo + 1]) - ty * (a - k[2 * lo]) >= -YIELD_SET_BAND * (abs(tx) + abs(ty))


@cython.boundscheck(False)
@cython.wraparound(False)
@cython.cdivision(True)
cdef inline (double, double) nearest_half(const YieldSet* s, double a, double b) noexcept nogil:
    """The nearest point of the table's half boundary to (a, b), a >= b, outside the set.

    Along the half arc (which turns by pi) the sign of g_i = (p - v_i) . t_i, t_i = v_{i+1} - v_i, goes from + to
    - once, at the nearest point: v_0 if g_0 <= 0, else a binary search finds the last edge i with g_i > 0 and the
    nearest point is on it (its foot clipped to the edge).
    """
    cdef const double* k = s.k
    cdef Py_ssize_t i = 0, mid, length = s.n - 1, half
    cdef double tx, ty, g, tau
    if (a - k[0]) * (k[2] - k[0]) + (b - k[1]) * (k[3] - k[1]) <= 0.0:
        return k[0], k[1]
    while length > 1:  # the last edge i in [0, n - 2] with g_i > 0 (branch-free body)
        half = length >> 1
        mid = i + half
        i = mid if (a - k[2 * mid]) * (k[2 * mid + 2] - k[2 * mid]) + (b - k[2 * mid + 1]) * (k[2 * mid + 3] - k[2 * mid + 1]) > 0.0 else i
        length -= half
    tx = k[2 * i + 2] - k[2 * i]
    ty = k[2 * i + 3] - k[2 * i + 1]
    g = (a - k[2 * i]) * tx + (b - k[2 * i + 1]) * ty
    tau = g / (tx * tx + ty * ty)
    if tau >= 1.0:
        return k[2 * i + 2], k[2 * i + 3]
    return k[2 * i] + tau * tx, k[2 * i + 1] + tau * ty


cdef inline (double, double) project_pair(const YieldSet* s, double k1, double k2) noexcept nogil:
    """Euclidean nearest point of the (full, symmetric) set to the eigenvalue pair (k1, k2), in the order given.

    A pair inside the set (YIELD_SET_BAND included) is returned unchanged, bit for bit.
    """
    return pair_projection(s, k1, k2)


cdef inline (double, double) pair_projection(const YieldSet* s, double k1, double k2) noexcept nogil:
    """project_pair under a second name, for ``_yield_set.pyx``, whose Python ``project_pair`` shadows the first."""
    cdef double p1, p2
    if k1 >= k2:
        if inside_half(s, k1, k2):
            return k1, k2
        return nearest_half(s, k1, k2)
    if inside_half(s, k2, k1):
        return k1, k2
    p1, p2 = nearest_half(s, k2, k1)
    return p2, p1


@cython.cdivision(True)
cdef inline (double, double, double) project_tensor(const YieldSet* s, double kxx, double kyy,
                                                    double kxy) noexcept nogil:
    """Frobenius-nearest admissible tensor to K = (kxx, kyy, kxy); K itself, bit for bit, if it is inside.

    Closed-form eigen-decomposition, K = m I + r (c, -c, s) with c = a / r, s = kxy / r (a = (kxx - kyy) / 2,
    r = sqrt(a^2 + kxy^2)): the eigenvalues m +- r are projected as a pair and recomposed on the same eigenvectors
    (Lewis: the projection onto a spectral convex set).  An isotropic K (r = 0) projects to an isotropic one.
    """
    cdef double m = 0.5 * (kxx + kyy), a = 0.5 * (kxx - kyy)
    cdef double r = sqrt(a * a + kxy * kxy)
    cdef double p1, p2, pm, pr
    if inside_half(s, m + r, m - r):
        return kxx, kyy, kxy
    p1, p2 = nearest_half(s, m + r, m - r)
    pm = 0.5 * (p1 + p2)
    if r == 0.0:
        return pm, pm, 0.0
    pr = 0.5 * (p1 - p2) / r
    return pm + pr * a, pm - pr * a, pr * kxy


@cython.boundscheck(False)
@cython.wraparound(False)
@cython.cdivision(True)
cdef inline (double, double, double) support_tensor(const YieldSet* s, double dxx, double dyy,
                                                    double dxy) noexcept nogil:
    """argmin over K in the set of K : D, D = (dxx, dyy, dxy): the associated (maximally dissipative) stress.

    K is coaxial with D, its smaller eigenvalue on D's larger one: over the table, minimise k2 d1 + k1 d2
    (d1 >= d2 the eigenvalues of D); along the half arc the increments (v_{i+1} - v_i) . (d2, d1) change sign
    once, from - to +, and a binary search finds the last edge along which they are < 0: its end is the minimiser
    (v_0 if there is none).  D = 0 gives K = I.
    """
    cdef const double* k = s.k
    cdef double m = 0.5 * (dxx + dyy), a = 0.5 * (dxx - dyy)
    cdef double r = sqrt(a * a + dxy * dxy)
    cdef double d1 = m + r, d2 = m - r, km, kh
    cdef Py_ssize_t lo = 0, last = 0, mid, length = s.n - 1, half
    if dxx == 0.0 and dyy == 0.0 and dxy == 0.0:
        return 1.0, 1.0, 0.0
    if (k[2] - k[0]) * d2 + (k[3] - k[1]) * d1 < 0.0:
        while length > 1:  # the last edge in [0, n - 2] along which K : D still decreases (branch-free body)
            half = length >> 1
            mid = last + half
            last = mid if (k[2 * mid + 2] - k[2 * mid]) * d2 + (k[2 * mid + 3] - k[2 * mid + 1]) * d1 < 0.0 else last
            length -= half
        lo = last + 1
    km = 0.5 * (k[2 * lo] + k[2 * lo + 1])
    if r == 0.0:
        return km, km, 0.0
    kh = 0.5 * (k[2 * lo + 1] - k[2 * lo]) / r  # (eigenvalue on D's major axis - the other) / (2 r)
    return km + kh * a, km - kh * a, kh * dxy
