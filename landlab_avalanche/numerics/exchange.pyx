# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The deviatoric stress of the earth-pressure law exchanged across the faces (capped face by face, or solved).

Compiled with Cython at install (``setup.py``).  The rows of
``deviatoric_exchange`` run on OpenMP threads where the compiler has
OpenMP, each row writing only its own faces, so the results do not depend
on the number of threads; the opt-in ``deviatoric_exchange_solved`` is
serial.  The laws themselves are those of ``physics/_earth_pressure.pxd``.
"""
from cython.parallel cimport prange
from libc.math cimport fabs, sqrt
from libc.stdint cimport int8_t, int64_t

from ..physics._earth_pressure cimport savage_hutter_k, yield_criterion_tensor
from .._compare cimport larger, smaller
from ._bed cimport EAST, NORTH, Dams, barrier_closed, bed_dot, bed_frame, face_weight, pair_span

from .codes import B_X, B_Y, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, P_XX, P_YY

cdef int8_t _CORE = CORE
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _BX = B_X, _BY = B_Y, _COS = COS_BETA
cdef Py_ssize_t _PXX = P_XX, _PYY = P_YY

from ..physics.earth_pressure import EARTH_PRESSURE_LAWS

#: ``model`` codes of ``deviatoric_exchange``: the laws whose K varies, by their code here (``physics.earth_pressure.EARTH_PRESSURE_LAWS``): 1 the
#: yield criterion, 2 Savage-Hutter (the kernels test these two codes).
EXCHANGE_MODELS = {name: law.exchange for name, law in EARTH_PRESSURE_LAWS.items() if law.exchange}
assert EXCHANGE_MODELS == {"yield_criterion": 1, "savage_hutter": 2}

cdef enum:
    #: Whether the faces exchange the tangential (shear) part of the deviatoric
    #: traction as well as its normal part (a compile-time constant, off).  The law is
    #: evaluated as a tensor in the bed's frame either way (``_deviatoric_tensor``).
    #: With the face-by-face safeguard of ``_face_impulse`` the shear traction made the
    #: result depend more on the grid's orientation, not less (a cap on a 35 deg
    #: plane, fall line at 30/45/60 deg to the grid, 2 m cells: the across-slope
    #: spread differs from the aligned run by up to 3.7 % with it, 3.5 % without;
    #: benchmarks/frame_indifference.py).
    EXCHANGE_SHEAR = 0

#: ``deviatoric_exchange_solved``: Jacobi sweeps of the face solve (0: the face-by-face cap of
#: ``deviatoric_exchange`` instead); the trial velocity includes the rest of the stage; the solve starts
#: from the last impulses; the shear traction is exchanged; which parts of the traction may drive
#: their relative motion where the law says so (1: normal, 2: tangential; never reversed either way).
#: (Shear driving, 2, gives the smallest rotation dependence but fails the shock and rest tests;
#: the documentation's verification page.)  Read at each call (Python level).
EXCHANGE_SWEEPS = 0  # opt-in: 8 solves the yield criterion's faces (benchmarks/exchange_solve.py measures it)
EXCHANGE_TRIAL = True
EXCHANGE_WARM = True
EXCHANGE_SOLVE_SHEAR = True
EXCHANGE_DRIVE = 0
#: The laws (``EXCHANGE_MODELS`` codes) whose faces are solved; the others keep the cap.
EXCHANGE_SOLVED_MODELS = (1,)

#: The solve's compile-time constants: the extension bound takes the law at a normal strain rate of
#: at least RATE_FLOOR gamma0; Jacobi damping, and the relative change that ends the sweeps.
cdef double _RATE_FLOOR = 10.0, _JACOBI_DAMPING = 0.5, _SOLVE_TOLERANCE = 1e-10
RATE_FLOOR, JACOBI_DAMPING, SOLVE_TOLERANCE = _RATE_FLOOR, _JACOBI_DAMPING, _SOLVE_TOLERANCE


cdef Law law_of(tuple law, table) except *:
    """The ``Law`` of a ``(model, gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi)`` tuple."""
    cdef Law out
    cdef const double[::1] values
    out.model, out.gamma0, out.k_min, out.k_max, out.cohesion_length, out.upsilon_max, out.cos2_phi = law
    out.table = NULL
    out.n = 0
    if table is not None:
        values = table
        if values.shape[0] > 1:
            out.table = &values[0]
            out.n = values.shape[0]
    if out.model == 1 and out.n < 2:
        raise ValueError("deviatoric_exchange: the yield criterion needs an upsilon table of at least 2 values")
    return out


cdef Faces _faces(const double* qn, const double* qt, const double* h, const double* p_n, const double* b_n,
                  const double* b_t, const double* cos_beta, const double* mu, const int8_t* status,
                  Py_ssize_t n_cols, double dn, double dt_len, bint x_face) noexcept nogil:
    cdef Faces f
    f.qn, f.qt, f.h, f.p_n, f.b_n, f.b_t, f.cos_beta, f.mu, f.status = qn, qt, h, p_n, b_n, b_t, cos_beta, mu, status
    f.n_cols, f.dn, f.dt_len, f.x_face = n_cols, dn, dt_len, x_face
    f.along = n_cols if x_face else 1
    return f


cdef inline double _u(const double* Q, const double* H, Py_ssize_t i) noexcept nogil:
    """Velocity component Q / H of a cell (m/s), 0 where it is dry (velocities are not stored)."""
    return Q[i] / H[i] if H[i] > 0.0 else 0.0


cdef inline (double, double) _tangential(double qn_0, double qt_0, double h_0, bint wet_0, double qn, double qt,
                                         double h, double qn_1, double qt_1, double h_1, bint wet_1,
                                         double d) noexcept nogil:
    """Derivatives (1/s) of the two velocity components of a wet cell (``qn``, ``qt``, ``h``) along a face.

    ``*_0`` and ``*_1`` are its neighbours behind and ahead along the face
    (``wet_*``: a wet core cell), ``d`` their spacing.  Centred between wet
    neighbours, one-sided where only one of them is wet, 0 where neither is: a
    dry cell or a wall is no part of the deforming mass, and its zero velocity
    beside a flow is no shear.
    """
    if wet_0 and wet_1:
        return (qn_1 / h_1 - qn_0 / h_0) / (2.0 * d), (qt_1 / h_1 - qt_0 / h_0) / (2.0 * d)
    if wet_1:
        return (qn_1 / h_1 - qn / h) / d, (qt_1 / h_1 - qt / h) / d
    if wet_0:
        return (qn / h - qn_0 / h_0) / d, (qt / h - qt_0 / h_0) / d
    return 0.0, 0.0


cdef inline (double, double) _along_face(const Faces* f, Py_ssize_t i) noexcept nogil:
    """``_tangential`` of cell i, its neighbours along the face read from the planes."""
    cdef Py_ssize_t i0 = i - f.along, i1 = i + f.along
    return _tangential(
        f.qn[i0], f.qt[i0], f.h[i0], f.status[i0] == _CORE and f.h[i0] > 0.0,
        f.qn[i], f.qt[i], f.h[i],
        f.qn[i1], f.qt[i1], f.h[i1], f.status[i1] == _CORE and f.h[i1] > 0.0, f.dt_len,
    )


cdef inline (double, double, double) _deviatoric_tensor(double d_xx, double d_xy, double d_yx, double d_yy,
                                                        double b_x, double b_y, const Law* law,
                                                        double cohesion_ratio, double tan_delta) noexcept nogil:
    """Horizontal components (T^XX, T^YY, T^XY) of the law's K - I as a bed tensor.

    ``d_jk = d u^j / d X^k`` are the horizontal derivatives of the velocity
    components (1/s), ``b_x``, ``b_y`` the bed gradient.  In an orthonormal
    bed frame E (``_bed.bed_frame``; rows e_a) the velocity gradient on bed
    lengths is ``L = E G D E^T`` (G the bed metric, D = d_jk), its strain
    rate ``gd_ab = L_ab + L_ba``; the law gives the tensor K_ab there
    (yield criterion: ``yield_criterion_tensor``, shear included, any frame;
    Savage-Hutter: diagonal in the downslope/cross-slope frame, K_x from
    L_11, K_y from L_22), and ``T = E^T (K - I) E`` carries it back: the
    deviatoric part of the depth-integrated pressure tensor is
    ``P_dev^ij = 0.5 g cos^2(beta) H^2 T^ij`` (at K = I, ``E^T E`` is the
    inverse metric g^ij of ``pressure_force``).
    """
    cdef double e1x, e1y, e2x, e2y, k11, k22, k12
    e1x, e1y, e2x, e2y = bed_frame(b_x, b_y, law.model == 2)
    cdef double g_xx = 1.0 + b_x * b_x
    cdef double g_xy = b_x * b_y
    cdef double g_yy = 1.0 + b_y * b_y
    cdef double a_xx = g_xx * d_xx + g_xy * d_yx  # A = G D
    cdef double a_xy = g_xx * d_xy + g_xy * d_yy
    cdef double a_yx = g_xy * d_xx + g_yy * d_yx
    cdef double a_yy = g_xy * d_xy + g_yy * d_yy
    cdef double l11 = e1x * (a_xx * e1x + a_xy * e1y) + e1y * (a_yx * e1x + a_yy * e1y)  # L = E A E^T
    cdef double l12 = e1x * (a_xx * e2x + a_xy * e2y) + e1y * (a_yx * e2x + a_yy * e2y)
    cdef double l21 = e2x * (a_xx * e1x + a_xy * e1y) + e2y * (a_yx * e1x + a_yy * e1y)
    cdef double l22 = e2x * (a_xx * e2x + a_xy * e2y) + e2y * (a_yx * e2x + a_yy * e2y)
    if law.model == 1:
        k11, k22, k12 = yield_criterion_tensor(
            2.0 * l11, 2.0 * l22, l12 + l21, law.table, law.n, law.gamma0, law.k_min, law.k_max, cohesion_ratio,
            law.upsilon_max,
        )
    else:
        k11, k22 = savage_hutter_k(l11, l22, law.cos2_phi, tan_delta)
        k12 = 0.0
    k11 -= 1.0
    k22 -= 1.0
    return (e1x * e1x * k11 + 2.0 * e1x * e2x * k12 + e2x * e2x * k22,
            e1y * e1y * k11 + 2.0 * e1y * e2y * k12 + e2y * e2y * k22,
            e1x * e1y * k11 + (e1x * e2y + e2x * e1y) * k12 + e2x * e2y * k22)


cdef inline (double, double) _face_impulse(const Faces* f, const Law* law, Py_ssize_t ia, Py_ssize_t ib, double dt,
                                           bint capped, double normal_rate) noexcept nogil:
    """Deviatoric stress impulse (j_n, j_t) (m2/s) across the face from cell ia to cell ib (the next along the axis).

    (j_n, j_t) are the horizontal components of the impulse along the face's
    normal and along the face.  The face's velocity gradient is that of the
    bed-parallel velocity: its derivatives across the face from the two
    cells' velocities, those along the face from their centred derivatives
    along it (``_tangential``), averaged.  The law is evaluated as a tensor
    on the bed (``_deviatoric_tensor``) and its traction on the face,
    ``S n`` with ``S = 0.5 g cos^2(beta) (K - I) H_a H_b``, is exchanged:
    its normal part, and its tangential (shear) part if ``EXCHANGE_SHEAR``.

    It acts as internal friction between the two cells (``capped``).  Its
    work on the pair is ``W = J . G . du``, the impulse J times their
    relative velocity du = u_b - u_a on the bed (G the bed metric); the face
    exchanges only while W < 0 (where the law's traction would drive the
    face's relative motion, e.g. lateral pressure at a front that spreads
    sideways while it compresses downslope, it exchanges nothing: a
    departure from the law, which is dissipative in total but not face by
    face), and J is scaled to at most
    ``0.5 |W| / (|J|_G^2 (1/H_a + 1/H_b))`` of itself, half of what would
    cancel the relative velocity along J.  So each face can stop its cells'
    relative motion but never drive or reverse it, and the exchange of all
    faces together never adds kinetic energy (each cell has four faces: by
    Cauchy-Schwarz the quadratic term of all of them is at most
    ``2 |J|_G^2 (1/H_a + 1/H_b)`` per face, which the half keeps below |W|).
    Cell b gains the impulse, cell a loses it.  Not ``capped``: the law at
    the normal strain rate ``normal_rate`` (1/s), whatever its work (the
    solve's bounds).
    """
    cdef double h_a = f.h[ia], h_b = f.h[ib]
    cdef double du = _u(f.qn, f.h, ib) - _u(f.qn, f.h, ia)
    cdef double du_t = _u(f.qt, f.h, ib) - _u(f.qt, f.h, ia)
    cdef double dun_a, dvt_a, dun_b, dvt_b, t_xx, t_yy, t_xy, t_nn, t_tn, j_n, j_t, bj, work, norm2, alpha
    if capped and du == 0.0 and du_t == 0.0:
        return 0.0, 0.0
    dun_a, dvt_a = _along_face(f, ia)
    dun_b, dvt_b = _along_face(f, ib)
    cdef double d_nn = du / f.dn if capped else normal_rate  # d u^n / d n
    cdef double d_tn = du_t / f.dn  # d u^t / d n
    cdef double d_nt = 0.5 * (dun_a + dun_b)  # d u^n / d t
    cdef double d_tt = 0.5 * (dvt_a + dvt_b)  # d u^t / d t
    cdef double bn = 0.5 * (f.b_n[ia] + f.b_n[ib])
    cdef double bt = 0.5 * (f.b_t[ia] + f.b_t[ib])
    cdef double cos2 = 0.5 * (f.cos_beta[ia] * f.cos_beta[ia] + f.cos_beta[ib] * f.cos_beta[ib])
    # c cot(phi) / P of the face (0 without cohesion: no square root then, the same 0)
    cdef double ratio = (law.cohesion_length / (sqrt(h_a * h_b) * cos2)
                         if law.model == 1 and law.cohesion_length != 0.0 else 0.0)
    cdef double tan_delta = 0.5 * (f.mu[ia] + f.mu[ib])
    if f.x_face:  # an X face: (n, t) = (X, Y)
        t_xx, t_yy, t_xy = _deviatoric_tensor(d_nn, d_nt, d_tn, d_tt, bn, bt, law, ratio, tan_delta)
        t_nn, t_tn = t_xx, t_xy
    else:  # a Y face: (n, t) = (Y, X)
        t_xx, t_yy, t_xy = _deviatoric_tensor(d_tt, d_tn, d_nt, d_nn, bt, bn, law, ratio, tan_delta)
        t_nn, t_tn = t_yy, t_xy
    # 0.5 g cos^2(beta) of the two cells, from their p_nn = 0.5 g cos^2 g^nn (g^nn = 1 - b_n^2 cos^2 > 0)
    cdef double half_g_cos2 = 0.5 * (
        f.p_n[ia] / (1.0 - f.b_n[ia] * f.b_n[ia] * (f.cos_beta[ia] * f.cos_beta[ia]))
        + f.p_n[ib] / (1.0 - f.b_n[ib] * f.b_n[ib] * (f.cos_beta[ib] * f.cos_beta[ib]))
    )
    cdef double scale = dt * half_g_cos2 * (h_a * h_b) / f.dn  # grouped: the same bits from either side (mirror)
    j_n = scale * t_nn
    j_t = scale * t_tn if EXCHANGE_SHEAR or not capped else 0.0
    if not capped:  # the law at the given normal strain rate, whatever its work
        return j_n, j_t
    bj = bn * j_n + bt * j_t
    work = j_n * du + j_t * du_t + bj * (bn * du + bt * du_t)
    if not work < 0.0:  # it would drive the relative motion (or does nothing)
        return 0.0, 0.0
    norm2 = j_n * j_n + j_t * j_t + bj * bj
    alpha = 0.5 * (-work) / (norm2 * (1.0 / h_a + 1.0 / h_b))
    if alpha < 1.0:
        j_n *= alpha
        j_t *= alpha
    return j_n, j_t


cdef inline bint _exchanging(const int8_t* status, const int8_t* moving, const double* h, Py_ssize_t ia,
                             Py_ssize_t ib) noexcept nogil:
    """Whether a face exchanges: between two wet core cells that may move."""
    return (status[ia] == _CORE and status[ib] == _CORE and h[ia] > 0.0 and h[ib] > 0.0
            and moving[ia] != 0 and moving[ib] != 0)


cdef inline void _add_impulse(double* F, Py_ssize_t plane, Py_ssize_t i_f, const Faces* f, Py_ssize_t ia,
                              Py_ssize_t ib, double j_n, double j_t, double dt) noexcept nogil:
    """Add the impulse (j_n, j_t) of a face to its momentum fluxes (components 1, 2, 3 of F, ``plane`` apart)."""
    cdef double flux_n = j_n * f.dn / dt
    cdef double flux_t = j_t * f.dn / dt
    F[plane + i_f] += flux_n
    F[2 * plane + i_f] += flux_t
    F[3 * plane + i_f] += 0.5 * (f.b_n[ia] + f.b_n[ib]) * flux_n + 0.5 * (f.b_t[ia] + f.b_t[ib]) * flux_t


cdef void faces_of_state(const double* u, const double* t, const double* mu, const int8_t* status, Py_ssize_t n_rows,
                         Py_ssize_t n_cols, double dx, double dy, Faces* fx, Faces* fy) noexcept nogil:
    """The ``Faces`` of the X and Y faces of a packed state ``u`` (parts, rows, cols) and terrain ``t``."""
    cdef Py_ssize_t plane = n_rows * n_cols
    fx[0] = _faces(u + _MX * plane, u + _MY * plane, u + _MASS * plane, t + _PXX * plane, t + _BX * plane,
                   t + _BY * plane, t + _COS * plane, mu, status, n_cols, dx, dy, True)
    fy[0] = _faces(u + _MY * plane, u + _MX * plane, u + _MASS * plane, t + _PYY * plane, t + _BY * plane,
                   t + _BX * plane, t + _COS * plane, mu, status, n_cols, dy, dx, False)


cdef void exchange_row(const Faces* fx, const Faces* fy, const Law* law, const int8_t* moving, double* FX, double* FY,
                       const int64_t* spans, Py_ssize_t n_rows, Py_ssize_t r, double dt, const Dams* dm) noexcept nogil:
    """The capped exchange of the X faces of row r and the Y faces between rows r and r + 1.

    None across a closed barrier of ``dm``; beside a dam's staircase a face
    exchanges its open share (``_bed.face_weight``), as its fluxes do.
    """
    cdef Py_ssize_t n_cols = fx.n_cols, c, c_lo, c_hi, ia
    cdef Py_ssize_t px = n_rows * (n_cols - 1), py = (n_rows - 1) * n_cols
    cdef double j_n, j_t, w
    c_lo = spans[2 * r] - 1 if spans[2 * r] - 1 > 0 else 0
    c_hi = spans[2 * r + 1] if spans[2 * r + 1] < n_cols - 1 else n_cols - 1
    for c in range(c_lo, c_hi):
        ia = r * n_cols + c
        if _exchanging(fx.status, moving, fx.h, ia, ia + 1) and not barrier_closed(dm, ia, EAST):
            j_n, j_t = _face_impulse(fx, law, ia, ia + 1, dt, True, 0.0)
            if dm != NULL:
                w = face_weight(dm, ia, ia + 1, 0)
                j_n, j_t = w * j_n, w * j_t
            if j_n != 0.0 or j_t != 0.0:
                _add_impulse(FX, px, r * (n_cols - 1) + c, fx, ia, ia + 1, j_n, j_t, dt)
    if r + 1 >= n_rows:
        return
    c_lo, c_hi = pair_span(spans, n_rows, r)
    for c in range(c_lo, c_hi):
        ia = r * n_cols + c
        if _exchanging(fy.status, moving, fy.h, ia, ia + n_cols) and not barrier_closed(dm, ia, NORTH):
            j_n, j_t = _face_impulse(fy, law, ia, ia + n_cols, dt, True, 0.0)
            if dm != NULL:
                w = face_weight(dm, ia, ia + n_cols, 1)
                j_n, j_t = w * j_n, w * j_t
            if j_n != 0.0 or j_t != 0.0:
                _add_impulse(FY, py, ia, fy, ia, ia + n_cols, j_n, j_t, dt)


def deviatoric_exchange(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                        const int8_t[:, ::1] moving, double[:, :, ::1] FX, double[:, :, ::1] FY,
                        const double[:, ::1] mu, table, tuple law, double dt, double dx, double dy,
                        const int64_t[::1] box, const int64_t[:, ::1] spans):
    """Add the deviatoric stress of the earth-pressure law to the face momentum fluxes.

    ``law`` is ``(model, gamma0, k_min, k_max, cohesion_length, upsilon_max,
    cos2_phi)``, ``model`` the law's code in ``EXCHANGE_MODELS``, ``table``
    its upsilon table (``yield_criteria.upsilon_table``).  The lateral
    pressure tensor ``0.5 K g_z h^2`` is split into its hydrostatic part
    (K = I, in ``pressure_force``) and the deviatoric part
    ``0.5 (K - I) g_z h^2``, a tensor in the bed's frame (``_deviatoric_tensor``),
    which is evaluated on each face between two wet cells with the face's
    velocity gradient and exchanged between them as a flux of momentum, its
    normal component (and its tangential one if ``EXCHANGE_SHEAR``,
    ``_face_impulse``): momentum is conserved, and every face only
    dissipates (the law is dissipative in the continuum; the grid keeps that
    face by face, see ``_face_impulse`` for what this drops).  (Cell-centred
    K with centred differences is not: a velocity zig-zag between cells
    leaves the centred strain rates at zero, and K switching between its
    active and passive values could then feed a deposit's creep for ever.)
    The vertical momentum flux takes the face's mean bed gradient, so the
    exchanged momentum stays in the bed's plane.  Run after ``limit_outflow``.

    ``T[P_XX]``, ``T[P_YY]`` are the cells' pressure coefficients at K = 1
    (they give 0.5 g cos^2(beta)).  This is the one place where the law's K
    enters the scheme (the time step takes its largest value).
    """
    cdef Law lw = law_of(law, table)
    cdef Py_ssize_t n_rows = U.shape[1], n_cols = U.shape[2]
    cdef Py_ssize_t r, r0 = box[0], r1 = box[1]
    cdef Faces fx, fy
    faces_of_state(&U[0, 0, 0], &T[0, 0, 0], &mu[0, 0], &status[0, 0], n_rows, n_cols, dx, dy, &fx, &fy)
    cdef const int8_t* mv = &moving[0, 0]
    cdef double* fx_ = &FX[0, 0, 0]
    cdef double* fy_ = &FY[0, 0, 0]
    cdef const int64_t* sp = &spans[0, 0]
    for r in prange(r0, r1, nogil=True, schedule="static"):
        exchange_row(&fx, &fy, &lw, mv, fx_, fy_, sp, n_rows, r, dt, NULL)


cdef inline double _normal_gradient(const double[:, ::1] UN, const double[:, ::1] UT, const double[:, ::1] b_n,
                                    const double[:, ::1] b_t, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """Normal component (G u)_n of a cell's velocity under its bed metric G = I + b b^T."""
    return UN[r, c] + b_n[r, c] * (b_n[r, c] * UN[r, c] + b_t[r, c] * UT[r, c])


cdef void _exchanged_velocity(const double[:, ::1] H, const double[:, ::1] HS, const double[:, ::1] QSX,
                              const double[:, ::1] QSY, const double[:, :, ::1] JX, const double[:, :, ::1] JY,
                              double[:, ::1] UX, double[:, ::1] UY, const int64_t[::1] box) noexcept nogil:
    """Velocities (UX, UY) of the cells in ``box`` after the face impulses: trial velocity QS / H, mass HS.

    Written as the differences of ``advect_momentum`` (after minus before
    along each axis), so that a mirror image gives the mirror velocities
    to the last bit.  (A cell on the grid's first row or column has its
    faces behind it at the other end, as a negative index reads them.)
    """
    cdef Py_ssize_t r, c, rm, cm
    cdef double h, dqx, dqy
    for r in range(box[0], box[1]):
        rm = r - 1 if r > 0 else JY.shape[1] - 1
        for c in range(box[2], box[3]):
            h = HS[r, c]
            if h <= 0.0:
                continue
            cm = c - 1 if c > 0 else JX.shape[2] - 1
            dqx = (JX[0, r, cm] - JX[0, r, c]) + (JY[1, rm, c] - JY[1, r, c])
            dqy = (JX[1, r, cm] - JX[1, r, c]) + (JY[0, rm, c] - JY[0, r, c])
            UX[r, c] = QSX[r, c] / H[r, c] + dqx / h
            UY[r, c] = QSY[r, c] / H[r, c] + dqy / h


cdef double _energy(const double[:, ::1] HS, const double[:, ::1] UX, const double[:, ::1] UY,
                    const double[:, ::1] b_x, const double[:, ::1] b_y, const int64_t[::1] box) noexcept nogil:
    """Twice the kinetic energy per unit area and density, summed over the cells of ``box`` (m3/s2)."""
    cdef Py_ssize_t r, c
    cdef double e = 0.0
    for r in range(box[0], box[1]):
        for c in range(box[2], box[3]):
            if HS[r, c] > 0.0:
                e += HS[r, c] * bed_dot(UX[r, c], UY[r, c], UX[r, c], UY[r, c], b_x[r, c], b_y[r, c])
    return e


cdef inline (Py_ssize_t, Py_ssize_t, Py_ssize_t, Py_ssize_t) _face_range(
        Py_ssize_t r0, Py_ssize_t r1, Py_ssize_t c0, Py_ssize_t c1, Py_ssize_t n_rows, Py_ssize_t n_cols,
        Py_ssize_t dr, Py_ssize_t dc) noexcept nogil:
    """The faces (rows [fr0, fr1), columns [fc0, fc1)) along (dr, dc) that touch the cells of the box [r0, r1) x [c0, c1)."""
    return (r0 - dr if r0 > 0 else r0, r1 if r1 < n_rows - dr else n_rows - dr,
            c0 - dc if c0 > 0 else c0, c1 if c1 < n_cols - dc else n_cols - dc)


def deviatoric_exchange_solved(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                               const int8_t[:, ::1] moving, const int8_t[:, ::1] rest, double[:, :, ::1] FX,
                               double[:, :, ::1] FY, const double[:, ::1] mu, table, tuple law, double dt, double dx,
                               double dy, const int64_t[::1] box, tuple options, tuple scratch,
                               const double[:, :, ::1] PF):
    """``deviatoric_exchange`` with the face impulses solved together instead of capped face by face.

    The trial velocity u* of each cell is the velocity of the stage without
    the exchange (``trial``: after the advective fluxes ``FX``, ``FY`` and
    the pressure force at K = 1, ``PF`` from ``advection.pressure_forces``;
    else the velocity at the start of the stage).  Each face's impulse
    J = (j_n, j_t) lies in a box: its normal part between the law's impulse
    at the normal strain rate +s (extension) and at -s (compression),
    s = |d u*_n / d n| (at least ``RATE_FLOOR`` gamma0), the rest of the
    gradient from u*, and 0; its tangential part (``shear``) between 0 and
    the law's shear traction at u* where that opposes u*'s tangential
    relative velocity (else 0).  J minimises the kinetic energy after the
    exchange in the box (projected Jacobi, at most ``sweeps`` sweeps, from
    the last J if ``warm``): a face that keeps extending takes the law's
    active stress, one that keeps being compressed the passive one, and one
    whose relative velocity the law would reverse sticks (its stress in
    between) - the implicit form of the rigid-plastic law.  If the sweeps
    leave the energy above that of u*, all J are scaled by the factor in
    [0, 1] that minimises it, so the exchange never adds kinetic energy to
    u*.  Momentum: every J is a face flux.  Serial: the result does not
    depend on the number of threads.  ``options`` is ``(trial, sweeps,
    warm, shear, drive)``; ``scratch`` is ``QSX, QSY, UX, UY, HS`` (rows,
    cols) and ``JX, JY, LX, LY, HX, HY, DX, DY`` (2, faces of each axis;
    ``JX``, ``JY`` kept between calls).
    Returns (scale factor, faces in the law, faces sticking).
    """
    cdef Law lw = law_of(law, table)
    cdef bint trial, warm, shear
    cdef int sweeps, drive, sweep, axis, k
    trial, sweeps, warm, shear, drive = options
    cdef double[:, ::1] QSX, QSY, UX, UY, HS
    cdef double[:, :, ::1] JX, JY, LX, LY, HX, HY, DX, DY
    QSX, QSY, UX, UY, HS, JX, JY, LX, LY, HX, HY, DX, DY = scratch
    cdef const double[:, ::1] H = U[_MASS], QX = U[_MX], QY = U[_MY]
    cdef const double[:, ::1] b_x = T[_BX], b_y = T[_BY], cos_beta = T[_COS], PXX = T[_PXX], PYY = T[_PYY]
    cdef Py_ssize_t n_rows = H.shape[0], n_cols = H.shape[1]
    cdef Py_ssize_t r0 = box[0], r1 = box[1], c0 = box[2], c1 = box[3], r, c, rb, cb, dr, dc, fr0, fr1, fc0, fc1
    cdef double qx, qy, h, fx, fy, e0, e1, du, du_t, rate, rate_ext, j_ext, t_ext, j_cmp, t_cmp
    cdef double lo, hi, j, lo_t, hi_t, j_t, law_t, bn, bt, change, grad, curv, j_old, alpha, lin, quad
    cdef double us, vs, ddx, ddy, dn
    cdef Py_ssize_t n_law = 0, n_stick = 0
    cdef Faces faces
    cdef double[:, ::1] QN, QT, UN, UT
    cdef const double[:, ::1] b_n, b_t
    cdef double[:, :, ::1] J, L, Hi, D, F
    for r in range(r0 - 1 if r0 - 1 > 0 else 0, r1 + 1 if r1 + 1 < n_rows else n_rows):
        for c in range(c0 - 1 if c0 - 1 > 0 else 0, c1 + 1 if c1 + 1 < n_cols else n_cols):
            qx, qy, h = QX[r, c], QY[r, c], H[r, c]
            if (trial and r0 <= r < r1 and c0 <= c < c1 and status[r, c] == _CORE and H[r, c] > 0.0
                    and moving[r, c] != 0):
                fx, fy = PF[0, r, c], PF[1, r, c]  # advection.pressure_forces of this stage
                qx += dt * (fx - (FX[1, r, c] - FX[1, r, c - 1]) / dx - (FY[2, r, c] - FY[2, r - 1, c]) / dy)
                qy += dt * (fy - (FX[2, r, c] - FX[2, r, c - 1]) / dx - (FY[1, r, c] - FY[1, r - 1, c]) / dy)
                # a cell that fills in the stage: its trial velocity over the new mass (a film would
                # otherwise take the whole inflow's momentum on its own mass)
                h = larger(h, h - dt * ((FX[0, r, c] - FX[0, r, c - 1]) / dx + (FY[0, r, c] - FY[0, r - 1, c]) / dy))
            if not h > 0.0:
                h, qx, qy = 0.0, 0.0, 0.0
            HS[r, c] = h
            UX[r, c] = qx / h if h > 0.0 else 0.0
            UY[r, c] = qy / h if h > 0.0 else 0.0
            # the law reads velocities as Q / H of the stage's start: the trial velocity in those terms
            QSX[r, c] = UX[r, c] * H[r, c]
            QSY[r, c] = UY[r, c] * H[r, c]
    e0 = _energy(HS, UX, UY, b_x, b_y, box)
    for axis in range(2):
        if axis == 0:
            QN, QT, UN, UT, b_n, b_t, J, L, Hi, dn, dr, dc = QSX, QSY, UX, UY, b_x, b_y, JX, LX, HX, dx, 0, 1
            faces = _faces(&QSX[0, 0], &QSY[0, 0], &H[0, 0], &PXX[0, 0], &b_x[0, 0], &b_y[0, 0], &cos_beta[0, 0],
                           &mu[0, 0], &status[0, 0], n_cols, dx, dy, True)
        else:
            QN, QT, UN, UT, b_n, b_t, J, L, Hi, dn, dr, dc = QSY, QSX, UY, UX, b_y, b_x, JY, LY, HY, dy, 1, 0
            faces = _faces(&QSY[0, 0], &QSX[0, 0], &H[0, 0], &PYY[0, 0], &b_y[0, 0], &b_x[0, 0], &cos_beta[0, 0],
                           &mu[0, 0], &status[0, 0], n_cols, dy, dx, False)
        fr0, fr1, fc0, fc1 = _face_range(r0, r1, c0, c1, n_rows, n_cols, dr, dc)
        for r in range(fr0, fr1):
            for c in range(fc0, fc1):
                rb, cb = r + dr, c + dc
                lo, hi, j, lo_t, hi_t, j_t = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
                if (status[r, c] == _CORE and status[rb, cb] == _CORE and HS[r, c] > 0.0 and HS[rb, cb] > 0.0
                        and moving[r, c] != 0 and moving[rb, cb] != 0):
                    du = UN[rb, cb] - UN[r, c]
                    du_t = UT[rb, cb] - UT[r, c]
                    rate = larger(fabs(du / dn), 1e-9 * lw.gamma0)  # the law has no value at a zero gradient
                    rate_ext = larger(rate, _RATE_FLOOR * lw.gamma0)
                    j_ext, t_ext = _face_impulse(&faces, &lw, r * n_cols + c, rb * n_cols + cb, dt, False, rate_ext)
                    j_cmp, t_cmp = _face_impulse(&faces, &lw, r * n_cols + c, rb * n_cols + cb, dt, False, -rate)
                    lo = smaller(j_ext, 0.0)  # extension: the law's stress unless it would drive the face apart
                    hi = larger(j_cmp, 0.0)
                    if drive & 1 and du > 0.0 and j_ext > 0.0:
                        lo = hi = j_ext
                    elif drive & 1 and du <= 0.0 and j_cmp < 0.0:
                        lo = hi = j_cmp
                    j = J[0, r, c] if warm and J[0, r, c] != 0.0 else (lo if du > 0.0 else hi)
                    j = smaller(larger(j, lo), hi)
                    if shear:
                        law_t = t_ext if du > 0.0 else t_cmp
                        bn = 0.5 * (b_n[r, c] + b_n[rb, cb])
                        bt = 0.5 * (b_t[r, c] + b_t[rb, cb])
                        if law_t * (du_t + bt * (bn * du + bt * du_t)) < 0.0:
                            lo_t = smaller(law_t, 0.0)
                            hi_t = larger(law_t, 0.0)
                        elif drive & 2:
                            lo_t = hi_t = law_t
                        j_t = J[1, r, c] if warm and J[1, r, c] != 0.0 else law_t
                        j_t = smaller(larger(j_t, lo_t), hi_t)
                L[0, r, c], Hi[0, r, c], J[0, r, c] = lo, hi, j
                L[1, r, c], Hi[1, r, c], J[1, r, c] = lo_t, hi_t, j_t
    _exchanged_velocity(H, HS, QSX, QSY, JX, JY, UX, UY, box)
    # projected Jacobi on the kinetic energy, each component of each face in its box, damped by the
    # number of face components that share a cell's velocity (order-free: mirror images stay mirror images)
    for sweep in range(sweeps):
        change = 0.0
        for axis in range(2):
            if axis == 0:
                UN, UT, b_n, b_t, L, Hi, D, dr, dc = UX, UY, b_x, b_y, LX, HX, DX, 0, 1
            else:
                UN, UT, b_n, b_t, L, Hi, D, dr, dc = UY, UX, b_y, b_x, LY, HY, DY, 1, 0
            fr0, fr1, fc0, fc1 = _face_range(r0, r1, c0, c1, n_rows, n_cols, dr, dc)
            for r in range(fr0, fr1):
                for c in range(fc0, fc1):
                    rb, cb = r + dr, c + dc
                    for k in range(2):
                        D[k, r, c] = 0.0
                        if L[k, r, c] == Hi[k, r, c]:
                            continue
                        if k == 0:
                            grad = _normal_gradient(UN, UT, b_n, b_t, rb, cb) - _normal_gradient(UN, UT, b_n, b_t, r, c)
                            curv = (1.0 + b_n[rb, cb] * b_n[rb, cb]) / HS[rb, cb] + (1.0 + b_n[r, c] * b_n[r, c]) / HS[r, c]
                        else:
                            grad = _normal_gradient(UT, UN, b_t, b_n, rb, cb) - _normal_gradient(UT, UN, b_t, b_n, r, c)
                            curv = (1.0 + b_t[rb, cb] * b_t[rb, cb]) / HS[rb, cb] + (1.0 + b_t[r, c] * b_t[r, c]) / HS[r, c]
                        D[k, r, c] = -grad / curv
        for axis in range(2):
            if axis == 0:
                J, L, Hi, D, dr, dc = JX, LX, HX, DX, 0, 1
            else:
                J, L, Hi, D, dr, dc = JY, LY, HY, DY, 1, 0
            fr0, fr1, fc0, fc1 = _face_range(r0, r1, c0, c1, n_rows, n_cols, dr, dc)
            for r in range(fr0, fr1):
                for c in range(fc0, fc1):
                    for k in range(2):
                        lo, hi = L[k, r, c], Hi[k, r, c]
                        if lo == hi:
                            continue
                        j_old = J[k, r, c]
                        j = smaller(larger(j_old + _JACOBI_DAMPING * D[k, r, c], lo), hi)
                        J[k, r, c] = j
                        change = larger(change, fabs(j - j_old) / (hi - lo))
        _exchanged_velocity(H, HS, QSX, QSY, JX, JY, UX, UY, box)
        if change < _SOLVE_TOLERANCE:
            break
    # the energy of the exchange from u*
    e1 = _energy(HS, UX, UY, b_x, b_y, box)
    alpha = 1.0
    if e1 > e0:
        lin = 0.0
        quad = 0.0
        for r in range(r0, r1):
            for c in range(c0, c1):
                h = HS[r, c]
                if h > 0.0:
                    us, vs = QSX[r, c] / H[r, c], QSY[r, c] / H[r, c]
                    ddx, ddy = UX[r, c] - us, UY[r, c] - vs
                    lin += h * bed_dot(us, vs, ddx, ddy, b_x[r, c], b_y[r, c])
                    quad += h * bed_dot(ddx, ddy, ddx, ddy, b_x[r, c], b_y[r, c])
        alpha = smaller(larger(-lin / quad, 0.0), 1.0) if quad > 0.0 else 0.0
    for axis in range(2):
        if axis == 0:
            J, L, Hi, F, dr, dc = JX, LX, HX, FX, 0, 1
            faces = _faces(&QSX[0, 0], &QSY[0, 0], &H[0, 0], &PXX[0, 0], &b_x[0, 0], &b_y[0, 0], &cos_beta[0, 0],
                           &mu[0, 0], &status[0, 0], n_cols, dx, dy, True)
        else:
            J, L, Hi, F, dr, dc = JY, LY, HY, FY, 1, 0
            faces = _faces(&QSY[0, 0], &QSX[0, 0], &H[0, 0], &PYY[0, 0], &b_y[0, 0], &b_x[0, 0], &cos_beta[0, 0],
                           &mu[0, 0], &status[0, 0], n_cols, dy, dx, False)
        fr0, fr1, fc0, fc1 = _face_range(r0, r1, c0, c1, n_rows, n_cols, dr, dc)
        for r in range(fr0, fr1):
            for c in range(fc0, fc1):
                if L[0, r, c] != Hi[0, r, c]:
                    n_law += 1
                    if L[0, r, c] < J[0, r, c] < Hi[0, r, c]:
                        n_stick += 1
                j = alpha * J[0, r, c]
                j_t = alpha * J[1, r, c]
                if j != 0.0 or j_t != 0.0:
                    _add_impulse(&F[0, 0, 0], F.shape[1] * F.shape[2], r * F.shape[2] + c, &faces, r * n_cols + c,
                                 (r + dr) * n_cols + c + dc, j, j_t, dt)
    return alpha, n_law, n_stick


# Python-level access to the face's law, for its unit tests (tests/test_frame_indifference.py).
def deviatoric_tensor(double d_xx, double d_xy, double d_yx, double d_yy, double b_x, double b_y, int model, table,
                      double gamma0, double k_min, double k_max, double cohesion_ratio, double upsilon_max,
                      double cos2_phi, double tan_delta):
    """:func:`_deviatoric_tensor` from Python: (T^XX, T^YY, T^XY) of the law's K - I at the velocity gradient d_jk."""
    cdef Law lw = law_of((model, gamma0, k_min, k_max, 0.0, upsilon_max, cos2_phi), table)
    return _deviatoric_tensor(d_xx, d_xy, d_yx, d_yy, b_x, b_y, &lw, cohesion_ratio, tan_delta)
