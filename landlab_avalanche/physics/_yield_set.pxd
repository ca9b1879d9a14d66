# The yield set of physics.yield_set for the compiled kernels: projection onto it and its support point.
#
# The set is spectral (it depends on a tensor's eigenvalues only, symmetric under k1 <-> k2) and convex; it is
# given by the table of physics.yield_set.yield_set_table: n vertices (k1, k2), k1 >= k2, of the half of its
# boundary below the diagonal, counter-clockwise about (1, 1) from the isotropic-extension point (k[0] = k[1])
# to the isotropic-compression point (k[2n-2] = k[2n-1]), with (1, 1) strictly inside.  Every search below is a
# binary search over the table, O(log n), or a gallop from a hint (``last_holding``); no allocation, no Python objects.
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


cdef enum:
    #: the monotone predicates of the table's searches (``holds``): the vertex at or before a ray about (1, 1);
    #: the foot of a point beyond an edge's start; K : D still decreasing along an edge
    RAY = 0
    FOOT = 1
    DESCENT = 2


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline bint holds(const double* k, int kind, Py_ssize_t i, double p, double q) noexcept nogil:
    """The search predicate ``kind`` at vertex or edge i (see ``last_holding``), for the point or direction (p, q)."""
    if kind == RAY:  # (p, q) = (a - 1, b - 1): vertex i's direction about (1, 1) is at or before the ray's
        return (k[2 * i] - 1.0) * q - (k[2 * i + 1] - 1.0) * p >= 0.0
    if kind == FOOT:  # (p, q) = (a, b): its projection on edge i's line lies beyond the edge's start
        return (p - k[2 * i]) * (k[2 * i + 2] - k[2 * i]) + (q - k[2 * i + 1]) * (k[2 * i + 3] - k[2 * i + 1]) > 0.0
    # DESCENT, (p, q) = (d1, d2): K : D decreases along edge i
    return (k[2 * i + 2] - k[2 * i]) * q + (k[2 * i + 3] - k[2 * i + 1]) * p < 0.0


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline Py_ssize_t last_holding(const YieldSet* s, int kind, double p, double q, Py_ssize_t* hint) noexcept nogil:
    """The last i in [0, n - 2] where predicate ``kind`` holds, given that it holds at 0 and turns false once.

    ``hint`` NULL: a binary search.  Else the search gallops from ``*hint``
    (the last answer for the same face: a step of 1, 2, 4, ... up or down
    until the predicate changes) and bisects the bracket it finds, so an
    answer near the hint costs a few evaluations instead of log2(n); the
    answer is the same (the only index where the predicate turns false), and
    it is written back to ``*hint``.
    """
    cdef const double* k = s.k
    cdef Py_ssize_t lo = 0, length = s.n - 1, top = s.n - 2, half, mid, step = 1, h, hi
    if hint != NULL:
        h = hint[0]
        h = 0 if h < 0 else (top if h > top else h)
        if holds(k, kind, h, p, q):
            lo = h
            while lo + step <= top and holds(k, kind, lo + step, p, q):
                lo = lo + step
                step = step << 1
            length = (lo + step if lo + step <= top + 1 else top + 1) - lo
        else:
            hi = h
            while True:
                if hi - step <= 0:
                    lo = 0
                    break
                if holds(k, kind, hi - step, p, q):
                    lo = hi - step
                    break
                hi = hi - step
                step = step << 1
            length = hi - lo
    while length > 1:  # [lo, lo + length): it holds at lo, not past the range (branch-free body)
        half = length >> 1
        mid = lo + half
        lo = mid if holds(k, kind, mid, p, q) else lo
        length -= half
    if hint != NULL:
        hint[0] = lo
    return lo


cdef extern from *:
    """
    #define LANDLAB_AVALANCHE_ATAN_C1 0.999267720979582
    #define LANDLAB_AVALANCHE_ATAN_C3 -0.32143048396193175
    #define LANDLAB_AVALANCHE_ATAN_C5 0.14661528907440333
    #define LANDLAB_AVALANCHE_ATAN_C7 -0.0391341486198383
    """
    #: atan(z) ~ z (C1 + C3 z^2 + C5 z^4 + C7 z^6) on [0, 1], least squares on Chebyshev nodes (fitted for this
    #: module): within 8.8e-5 rad, 3 % of the polar step of a 1024-vertex table
    const double ATAN_C1 "LANDLAB_AVALANCHE_ATAN_C1"
    const double ATAN_C3 "LANDLAB_AVALANCHE_ATAN_C3"
    const double ATAN_C5 "LANDLAB_AVALANCHE_ATAN_C5"
    const double ATAN_C7 "LANDLAB_AVALANCHE_ATAN_C7"


@cython.cdivision(True)
cdef inline Py_ssize_t ray_guess(const YieldSet* s, double p, double q) noexcept nogil:
    """The edge whose polar sector about (1, 1) holds the direction (p, q), q <= p, if the table is uniform in polar angle.

    ``yield_set_table`` spaces its vertices evenly in polar angle from -3 pi / 4
    to pi / 4, so the edge follows from the angle (to about 1e-4 rad, without
    libm's atan2); it is a start for ``last_holding`` (RAY), which corrects it
    to the exact edge in a step or two (and in O(log n) for any other table).
    """
    cdef double ap = abs(p), aq = abs(q), z, z2, t
    cdef Py_ssize_t i
    if ap == 0.0 and aq == 0.0:
        return 0
    z = (aq / ap) if aq <= ap else (ap / aq)
    z2 = z * z
    t = z * (ATAN_C1 + z2 * (ATAN_C3 + z2 * (ATAN_C5 + z2 * ATAN_C7)))
    if aq > ap:
        t = 1.5707963267948966 - t
    if p < 0.0:
        t = 3.141592653589793 - t
    if q < 0.0:
        t = -t
    i = <Py_ssize_t>((t + 2.356194490192345) * ((s.n - 1) / 3.141592653589793))
    return 0 if i < 0 else (s.n - 2 if i > s.n - 2 else i)


@cython.boundscheck(False)
@cython.wraparound(False)
@cython.cdivision(True)
cdef inline bint inside_half(const YieldSet* s, double a, double b, Py_ssize_t* hint) noexcept nogil:
    """Whether (a, b), a >= b, lies in the set (its boundary and YIELD_SET_BAND outside it included).

    The vertices' polar angles about (1, 1) increase along the table over exactly pi, so the sign of the cross
    product of a vertex's direction with (a - 1, b - 1) is monotone: a search (``last_holding``, RAY) brackets
    the ray of (a, b) between vertices lo and lo + 1 without any angle, and (a, b) is inside iff it is left of
    that edge.  ``hint``: see ``last_holding`` (NULL: none).
    """
    cdef const double* k = s.k
    cdef Py_ssize_t lo = last_holding(s, RAY, a - 1.0, b - 1.0, hint), hi = lo + 1
    cdef double tx = k[2 * hi] - k[2 * lo], ty = k[2 * hi + 1] - k[2 * lo + 1]
    # cross(t, p - v_lo) = |t| x (signed distance of p, > 0 inside); |tx| + |ty| >= |t| makes the band at most
    # sqrt(2) YIELD_SET_BAND.
    return tx * (b - k[2 * lo + 1]) - ty * (a - k[2 * lo]) >= -YIELD_SET_BAND * (abs(tx) + abs(ty))


@cython.boundscheck(False)
@cython.wraparound(False)
@cython.cdivision(True)
cdef inline (double, double) nearest_half(const YieldSet* s, double a, double b, Py_ssize_t* hint) noexcept nogil:
    """The nearest point of the table's half boundary to (a, b), a >= b, outside the set.

    Along the half arc (which turns by pi) the sign of g_i = (p - v_i) . t_i, t_i = v_{i+1} - v_i, goes from + to
    - once, at the nearest point: v_0 if g_0 <= 0, else the search (``last_holding``, FOOT) finds the last edge i
    with g_i > 0 and the nearest point is on it (its foot clipped to the edge).
    """
    cdef const double* k = s.k
    cdef Py_ssize_t i
    cdef double tx, ty, g, tau
    if not holds(k, FOOT, 0, a, b):
        return k[0], k[1]
    i = last_holding(s, FOOT, a, b, hint)
    tx = k[2 * i + 2] - k[2 * i]
    ty = k[2 * i + 3] - k[2 * i + 1]
    g = (a - k[2 * i]) * tx + (b - k[2 * i + 1]) * ty
    tau = g / (tx * tx + ty * ty)
    if tau >= 1.0:
        return k[2 * i + 2], k[2 * i + 3]
    return k[2 * i] + tau * tx, k[2 * i + 1] + tau * ty


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline (double, double) nearest_half_from(const YieldSet* s, double a, double b, Py_ssize_t ray,
                                               Py_ssize_t* foot_hint) noexcept nogil:
    """``nearest_half`` whose search gallops from ``*foot_hint`` (the face's last foot), checked, else from ``ray``.

    A point outside the set near the diagonal makes the search's predicate
    hold again at the arc's far end (past the distance's maximum, on edges
    that face away from the point), where a gallop from a remote start
    could land: an answer on an edge the point lies behind is refused and
    the search is made again from ``ray``, the edge the point's ray crosses
    (the inside test's answer), from which the predicate turns once.
    """
    cdef const double* k = s.k
    cdef Py_ssize_t i, start
    cdef double tx, ty, g, tau
    if not holds(k, FOOT, 0, a, b):
        return k[0], k[1]
    start = foot_hint[0]
    i = last_holding(s, FOOT, a, b, &start)
    tx = k[2 * i + 2] - k[2 * i]
    ty = k[2 * i + 3] - k[2 * i + 1]
    if tx * (b - k[2 * i + 1]) - ty * (a - k[2 * i]) >= 0.0:  # the point is not outside edge i's line
        start = ray
        i = last_holding(s, FOOT, a, b, &start)
        tx = k[2 * i + 2] - k[2 * i]
        ty = k[2 * i + 3] - k[2 * i + 1]
    foot_hint[0] = i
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
        if inside_half(s, k1, k2, NULL):
            return k1, k2
        return nearest_half(s, k1, k2, NULL)
    if inside_half(s, k2, k1, NULL):
        return k1, k2
    p1, p2 = nearest_half(s, k2, k1, NULL)
    return p2, p1


@cython.cdivision(True)
cdef inline (double, double, double) project_tensor(const YieldSet* s, double kxx, double kyy, double kxy,
                                                    Py_ssize_t* foot_hint) noexcept nogil:
    """Frobenius-nearest admissible tensor to K = (kxx, kyy, kxy); K itself, bit for bit, if it is inside.

    Closed-form eigen-decomposition, K = m I + r (c, -c, s) with c = a / r, s = kxy / r (a = (kxx - kyy) / 2,
    r = sqrt(a^2 + kxy^2)): the eigenvalues m +- r are projected as a pair and recomposed on the same eigenvectors
    (Lewis: the projection onto a spectral convex set).  An isotropic K (r = 0) projects to an isotropic one.
    ``foot_hint``: NULL, binary searches; else where the nearest point's search starts (``last_holding``), e.g.
    the face's last answer, updated (``nearest_half_from``), and the inside test's search starts at the edge
    of the pair's polar angle (``ray_guess``).  The result does not depend on the starts.
    """
    cdef double m = 0.5 * (kxx + kyy), a = 0.5 * (kxx - kyy)
    cdef double r = sqrt(a * a + kxy * kxy)
    cdef double p1, p2, pm, pr
    cdef Py_ssize_t ray
    if foot_hint == NULL:
        if inside_half(s, m + r, m - r, NULL):
            return kxx, kyy, kxy
        p1, p2 = nearest_half(s, m + r, m - r, NULL)
    else:
        ray = ray_guess(s, m + r - 1.0, m - r - 1.0)
        if inside_half(s, m + r, m - r, &ray):
            return kxx, kyy, kxy
        p1, p2 = nearest_half_from(s, m + r, m - r, ray, foot_hint)
    pm = 0.5 * (p1 + p2)
    if r == 0.0:
        return pm, pm, 0.0
    pr = 0.5 * (p1 - p2) / r
    return pm + pr * a, pm - pr * a, pr * kxy


@cython.boundscheck(False)
@cython.wraparound(False)
@cython.cdivision(True)
cdef inline (double, double, double) support_tensor(const YieldSet* s, double dxx, double dyy, double dxy,
                                                    Py_ssize_t* hint) noexcept nogil:
    """argmin over K in the set of K : D, D = (dxx, dyy, dxy): the associated (maximally dissipative) stress.

    K is coaxial with D, its smaller eigenvalue on D's larger one: over the table, minimise k2 d1 + k1 d2
    (d1 >= d2 the eigenvalues of D); along the half arc the increments (v_{i+1} - v_i) . (d2, d1) change sign
    once, from - to +, and the search (``last_holding``, DESCENT; ``hint`` as in ``project_tensor``) finds the
    last edge along which they are < 0: its end is the minimiser (v_0 if there is none).  D = 0 gives K = I.
    """
    cdef const double* k = s.k
    cdef double m = 0.5 * (dxx + dyy), a = 0.5 * (dxx - dyy)
    cdef double r = sqrt(a * a + dxy * dxy)
    cdef double d1 = m + r, d2 = m - r, km, kh
    cdef Py_ssize_t lo = 0
    if dxx == 0.0 and dyy == 0.0 and dxy == 0.0:
        return 1.0, 1.0, 0.0
    if holds(k, DESCENT, 0, d1, d2):
        lo = last_holding(s, DESCENT, d1, d2, hint) + 1
    km = 0.5 * (k[2 * lo] + k[2 * lo + 1])
    if r == 0.0:
        return km, km, 0.0
    kh = 0.5 * (k[2 * lo + 1] - k[2 * lo]) / r  # (eigenvalue on D's major axis - the other) / (2 r)
    return km + kh * a, km - kh * a, kh * dxy
