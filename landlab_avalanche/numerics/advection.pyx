# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The flux stage: limited reconstruction, central-upwind face fluxes, the outflow limiter, mass and momentum updates.

Compiled with Cython at install (``setup.py``); the rows of ``face_fluxes``,
``limit_outflow`` and ``advect_momentum`` run on OpenMP threads where the
compiler has OpenMP, each row writing only its own faces and cells, so the
results do not depend on the number of threads.  The pressure force of the
cells (the K = 1 part of the earth pressure) is computed here too.
"""
from cython.parallel cimport parallel, prange
from libc.math cimport fabs, nextafterf, sqrt
from libc.stdint cimport int8_t, int64_t

from .._compare cimport larger, smaller
from ._bed cimport (
    CORE_NODE, DAM_BIT, EAST, NORTH, SOUTH, WALL, WEST, Dams, above_crest, across_dam, barrier_closed, barrier_reaction,
    cone_projection, dams_of, face_weight, neighbour, off_normal, pair_span, pressure_xy, wall_reaction,
)
from .exchange cimport Faces, Law, exchange_row, faces_of_state, law_of
from .fluxes cimport central_upwind, mass_viscosity
from .reconstruct cimport limited_slope

from .codes import (
    AT_REST, B_X, B_Y, CLOSED, CORE, COS_BETA, IN_MOTION, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING, P_XX, P_YY,
)

if CLOSED != WALL or CORE != CORE_NODE:  # the compiled helpers of _bed.pxd spell Landlab's codes out
    raise ImportError(f"landlab_avalanche: NodeStatus CLOSED={CLOSED}, CORE={CORE}, the kernels expect {WALL}, {CORE_NODE}")

cdef int8_t _CORE = CORE, _CLOSED = CLOSED, _MOVING = MOVING, _AT_REST = AT_REST, _IN_MOTION = IN_MOTION
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _BX = B_X, _BY = B_Y, _COS = COS_BETA
cdef Py_ssize_t _PXX = P_XX, _PYY = P_YY

ctypedef (double, double, double, double) quad

cdef extern from *:
    """
    #ifdef _OPENMP
    #include <omp.h>
    static int landlab_avalanche_max_threads(void) { return omp_get_max_threads(); }
    #else
    static int landlab_avalanche_max_threads(void) { return 1; }
    #endif
    """
    int _max_threads "landlab_avalanche_max_threads" () nogil


cdef inline (double, double, double) _velocity(double h, double qn, double qt, double bn, double bt) noexcept nogil:
    """(u_n, u_t, u_z) of a cell from its state: u = Q / H (0 where dry), u_z = b_n u_n + b_t u_t."""
    cdef double un, ut
    if h <= 0.0:
        return 0.0, 0.0, 0.0
    un = qn / h
    ut = qt / h
    return un, ut, bn * un + bt * ut


cdef inline quad _face_value(double h_m, double h_0, double h_p, double qn_m, double qn_0, double qn_p, double qt_m,
                             double qt_0, double qt_p, double bn_m, double bn_0, double bn_p, double bt_m,
                             double bt_0, double bt_p, bint limited, double sign) noexcept nogil:
    """H, u_n, u_t, u_z of a cell (values ``*_0``) reconstructed toward its face in direction ``sign``.

    ``*_m`` and ``*_p`` are the values of its neighbours behind and ahead
    along the face normal (H, the momentum components normal and tangential
    to the face, and the bed slopes along them); ``limited`` is False next to
    a boundary (first order there).
    """
    cdef double un, ut, uz, h, un_m, ut_m, uz_m, un_p, ut_p, uz_p
    if h_0 <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    un, ut, uz = _velocity(h_0, qn_0, qt_0, bn_0, bt_0)
    h = h_0
    if limited:
        h = h + sign * 0.5 * limited_slope(h_m, h_0, h_p)
        if h_m > 0.0 and h_p > 0.0:
            un_m, ut_m, uz_m = _velocity(h_m, qn_m, qt_m, bn_m, bt_m)
            un_p, ut_p, uz_p = _velocity(h_p, qn_p, qt_p, bn_p, bt_p)
            un = un + sign * 0.5 * limited_slope(un_m, un, un_p)
            ut = ut + sign * 0.5 * limited_slope(ut_m, ut, ut_p)
            uz = uz + sign * 0.5 * limited_slope(uz_m, uz, uz_p)
    return h, un, ut, uz


cdef inline double _ghost_normal_velocity(double un_core, int8_t ghost_status, double outward_sign) noexcept nogil:
    """Normal velocity of the ghost state: a mirror at walls and for inflow, a copy for outflow."""
    if ghost_status != _CLOSED and un_core * outward_sign > 0.0:
        return un_core
    return -un_core


cdef inline quad _riemann(int8_t s_l, int8_t s_r, int8_t m_l, int8_t m_r, double h_l, double un_l, double ut_l,
                          double uz_l, double pnn_l, double bn_l, double h_r, double un_r, double ut_r, double uz_r,
                          double pnn_r, double bn_r) noexcept nogil:
    """Advective flux at a face from the two sides' statuses, states of motion and face states.

    A side state is (H, u_n, u_t, u_z, P_nn / H^2, b_n), with b_n the bed slope
    along the face normal (for the vertical velocity of a mirrored ghost).  A
    non-core side is a ghost state that moves with its core neighbour.  Between
    two moving cells the flux is central-upwind; where only one side moves, the
    resting side gives nothing and the flux is the moving side's own outflow,
    if it points across the face; between resting cells there is no flux.
    """
    cdef double f_h, f_n, f_t, f_z
    if s_l != _CORE:
        h_l, ut_l, pnn_l, m_l = h_r, ut_r, pnn_r, m_r
        un_l = _ghost_normal_velocity(un_r, s_l, -1.0)
        uz_l = uz_r + bn_r * (un_l - un_r)
    elif s_r != _CORE:
        h_r, ut_r, pnn_r, m_r = h_l, ut_l, pnn_l, m_l
        un_r = _ghost_normal_velocity(un_l, s_r, 1.0)
        uz_r = uz_l + bn_l * (un_r - un_l)
    if m_l == _MOVING and m_r == _MOVING:
        f_h, f_n, f_t, f_z = central_upwind(
            h_l, un_l, ut_l, uz_l, sqrt(2.0 * pnn_l * h_l), h_r, un_r, ut_r, uz_r, sqrt(2.0 * pnn_r * h_r)
        )
    elif m_l == _MOVING and un_l > 0.0:
        f_h = h_l * un_l
        f_n = f_h * un_l
        f_t = f_h * ut_l
        f_z = f_h * uz_l
    elif m_r == _MOVING and un_r < 0.0:
        f_h = h_r * un_r
        f_n = f_h * un_r
        f_t = f_h * ut_r
        f_z = f_h * uz_r
    else:
        return 0.0, 0.0, 0.0, 0.0
    if s_l == _CLOSED or s_r == _CLOSED:
        f_h = 0.0
    elif (s_l != _CORE and f_h > 0.0) or (s_r != _CORE and f_h < 0.0):
        f_h = 0.0  # open boundaries only let mass out
    return f_h, f_n, f_t, f_z


cdef inline double _over_crest(const Dams* dm, const double* h_, const double* pn_, const double* pt_, double pnt_l,
                              double pnt_r, Py_ssize_t plane, int axis, Py_ssize_t i_0, Py_ssize_t i_b, double un_l,
                              double ut_l, double un_r, double ut_r) noexcept nogil:
    """The mass flux over the crest of an open dam face (per unit face length, m2/s), from cell i_0 to i_b.

    The layers above the crest on the two sides (``_bed.above_crest``) meet
    in a Riemann problem along the *dam's* normal (``Dams.normal``), solved
    with the central-upwind flux: the layers' velocities there, their own
    wave speeds ``sqrt(2 p_nu h)`` with the pressure coefficient along the
    dam's normal nu, ``p_nu = nu_n^2 p_nn + 2 nu_n nu_t p_nt + nu_t^2 p_tt``
    (``pn_``, ``pt_``: the cells' coefficients along the face's normal and
    along the face; ``pnt_l``, ``pnt_r``: the two cells' p_XY, ``_bed.pressure_xy``).
    The flux is that of a weir: a layer at
    rest above the crest spills over it at a rate set by its head, whatever
    the width of the cells and whether friction holds the column below it,
    and the flow along the dam crosses none.  Each face passes the line's
    flux times the cosine between the two normals, so a staircase of faces
    under an oblique dam passes what the straight line would.
    """
    cdef Py_ssize_t k = 2 * axis * plane + i_0
    cdef double nu_n = dm.normal[k], nu_t = dm.normal[k + plane]
    cdef int side = EAST if axis == 0 else NORTH
    cdef double a_l = above_crest(dm, h_, i_0, side), a_r = above_crest(dm, h_, i_b, side + 2)
    cdef double w_l = un_l * nu_n + ut_l * nu_t, w_r = un_r * nu_n + ut_r * nu_t
    cdef double q = 0.0, p_l, p_r
    if a_l > 0.0 or a_r > 0.0:
        if a_l <= 0.0:  # a dry side does not bound the speeds
            w_l = w_r
        elif a_r <= 0.0:
            w_r = w_l
        p_l = nu_n * nu_n * pn_[i_0] + 2.0 * nu_n * nu_t * pnt_l + nu_t * nu_t * pt_[i_0]
        p_r = nu_n * nu_n * pn_[i_b] + 2.0 * nu_n * nu_t * pnt_r + nu_t * nu_t * pt_[i_b]
        q = central_upwind(a_l, w_l, 0.0, 0.0, sqrt(2.0 * p_l * a_l), a_r, w_r, 0.0, 0.0, sqrt(2.0 * p_r * a_r))[0]
    return q * nu_n


cdef inline bint _lifts_mass(double v, double h_a, double h_b, double b_a, double b_b, double cos_a, double cos_b,
                             double d) noexcept nogil:
    """Whether a mass flux ``v`` from cell a to cell b (negative: from b to a) climbs the hydrostatic head.

    Mass added to a column raises its potential energy by g times the head
    ``z + cos^2(beta) H`` (the bed's height and the column's hydrostatic
    head, ``cos_*`` the cells' cos(beta)).  ``b_a``, ``b_b``: the bed's
    slopes along the face normal, ``d`` the cells' spacing (m), so
    ``z_b - z_a = d (b_a + b_b) / 2``.
    """
    cdef double rise = 0.5 * (b_a + b_b) * d + cos_b * cos_b * h_b - cos_a * cos_a * h_a  # the head's, a to b
    return (v > 0.0 and rise >= 0.0) or (v < 0.0 and rise <= 0.0)


cdef inline void _face(const double* U, const double* T, const int8_t* status, const int8_t* moving, double* F,
                       Py_ssize_t n_rows, Py_ssize_t n_cols, int axis, Py_ssize_t r, Py_ssize_t c, double d,
                       const Dams* dm) noexcept nogil:
    """The advective flux of one face: an X face (``axis`` 0, cells (r, c), (r, c + 1)) or a Y face (rows r, r + 1).

    Raw pointers to C-contiguous arrays (``U``, ``T`` packed (parts, rows, cols); ``F`` the face fluxes of
    the axis, (4, rows, cols - 1) or (4, rows - 1, cols)): the index arithmetic is spelt out, which the
    compiler optimises better than memoryview indexing.

    A face with a dam (``dm``, ``numerics.dams``) is a wall while it is closed (no flux: the walls' reaction
    takes up what moves into it); open, what lies above the crest passes over the top as over a weir
    (``_over_crest``), with the velocity of the side it leaves.  A face beside a closed dam's staircase passes
    its open share (``_bed.face_weight``) of its flux.

    Between two moving cells the central-upwind viscosity ``w (H_r - H_l)`` (``fluxes.mass_viscosity``)
    carries mass from the thicker cell to the thinner whatever drives the flow.  Where it would take
    mass out of a cell without momentum (one the last step held) up the hydrostatic head
    (``_lifts_mass``; ``d`` the cells' spacing along the axis), it is left out: a held pile thinning up
    a slope (against a dam, or a deposit below it) would otherwise spread up the slope step after step,
    into its held neighbours or a film sliding past, driven by nothing in the flow, and gain energy.
    Down the head (a heap spreading on flat ground or down its slope) the viscosity releases energy and
    is kept, and a held cell still takes up what reaches it.
    """
    cdef Py_ssize_t plane = n_rows * n_cols
    cdef Py_ssize_t f_cols = n_cols - 1 if axis == 0 else n_cols
    cdef Py_ssize_t f_plane = n_rows * (n_cols - 1) if axis == 0 else (n_rows - 1) * n_cols
    cdef const double* h_ = U + _MASS * plane
    cdef const double* qn_ = U + (_MX if axis == 0 else _MY) * plane
    cdef const double* qt_ = U + (_MY if axis == 0 else _MX) * plane
    cdef const double* bn_ = T + (_BX if axis == 0 else _BY) * plane
    cdef const double* bt_ = T + (_BY if axis == 0 else _BX) * plane
    cdef const double* pn_ = T + (_PXX if axis == 0 else _PYY) * plane
    cdef const double* pt_ = T + (_PYY if axis == 0 else _PXX) * plane
    cdef const double* cos_ = T + _COS * plane
    cdef Py_ssize_t dr = 0 if axis == 0 else 1, dc = 1 if axis == 0 else 0
    cdef Py_ssize_t rb = r + dr, cb = c + dc, rm, rp, cm, cp, i_m, i_0, i_b, i_p, i_f
    cdef int8_t s_l = status[r * n_cols + c], s_r = status[rb * n_cols + cb]
    cdef int side = EAST if axis == 0 else NORTH
    cdef double h, un, ut, uz, w
    cdef bint held_l, held_r
    cdef double h_l = 0.0, un_l = 0.0, ut_l = 0.0, uz_l = 0.0, pnn_l = 0.0, bn_l = 0.0
    cdef double h_r = 0.0, un_r = 0.0, ut_r = 0.0, uz_r = 0.0, pnn_r = 0.0, bn_r = 0.0
    cdef quad f
    i_f = r * f_cols + c
    rm = r - dr if r - dr > 0 else 0  # the cell before a, and the one after b, along the axis (clipped)
    rp = rb + dr if rb + dr < n_rows - 1 else n_rows - 1
    i_0 = r * n_cols + c
    i_b = rb * n_cols + cb
    if (s_l != _CORE and s_r != _CORE) or (h_[i_0] <= 0.0 and h_[i_b] <= 0.0):
        F[i_f] = 0.0
        F[f_plane + i_f] = 0.0
        F[2 * f_plane + i_f] = 0.0
        F[3 * f_plane + i_f] = 0.0
        return
    cm = c - dc if c - dc > 0 else 0
    cp = cb + dc if cb + dc < n_cols - 1 else n_cols - 1
    i_m = rm * n_cols + cm
    i_p = rp * n_cols + cp
    if dm != NULL and (dm.bar[i_0] & (DAM_BIT << side)):
        if barrier_closed(dm, i_0, side):
            F[i_f] = 0.0
            F[f_plane + i_f] = 0.0
            F[2 * f_plane + i_f] = 0.0
            F[3 * f_plane + i_f] = 0.0
            return
        un_l, ut_l, uz_l = _velocity(h_[i_0], qn_[i_0], qt_[i_0], bn_[i_0], bt_[i_0])
        un_r, ut_r, uz_r = _velocity(h_[i_b], qn_[i_b], qt_[i_b], bn_[i_b], bt_[i_b])
        h = _over_crest(dm, h_, pn_, pt_, _pxy(T, plane, n_cols, r, c), _pxy(T, plane, n_cols, rb, cb), plane, axis,
                        i_0, i_b, un_l, ut_l, un_r, ut_r)
        if h < 0.0:  # what passes carries the velocity of the side it leaves
            un_l, ut_l, uz_l = un_r, ut_r, uz_r
        F[i_f] = h
        F[f_plane + i_f] = h * un_l
        F[2 * f_plane + i_f] = h * ut_l
        F[3 * f_plane + i_f] = h * uz_l
        return
    if s_l == _CORE:
        h, un, ut, uz = _face_value(
            h_[i_m], h_[i_0], h_[i_b], qn_[i_m], qn_[i_0], qn_[i_b], qt_[i_m], qt_[i_0], qt_[i_b],
            bn_[i_m], bn_[i_0], bn_[i_b], bt_[i_m], bt_[i_0], bt_[i_b], status[i_m] == _CORE and s_r == _CORE, 1.0,
        )
        h_l, un_l, ut_l, uz_l, pnn_l, bn_l = h, un, ut, uz, pn_[i_0], bn_[i_0]
    if s_r == _CORE:
        h, un, ut, uz = _face_value(
            h_[i_0], h_[i_b], h_[i_p], qn_[i_0], qn_[i_b], qn_[i_p], qt_[i_0], qt_[i_b], qt_[i_p],
            bn_[i_0], bn_[i_b], bn_[i_p], bt_[i_0], bt_[i_b], bt_[i_p], s_l == _CORE and status[i_p] == _CORE, -1.0,
        )
        h_r, un_r, ut_r, uz_r, pnn_r, bn_r = h, un, ut, uz, pn_[i_b], bn_[i_b]
    f = _riemann(s_l, s_r, moving[i_0], moving[i_b], h_l, un_l, ut_l, uz_l, pnn_l, bn_l,
                 h_r, un_r, ut_r, uz_r, pnn_r, bn_r)
    if s_l == _CORE and s_r == _CORE and moving[i_0] == _MOVING and moving[i_b] == _MOVING:
        # a cell without momentum gives no mass up the head through the viscosity (see the docstring)
        held_l = qn_[i_0] == 0.0 and qt_[i_0] == 0.0
        held_r = qn_[i_b] == 0.0 and qt_[i_b] == 0.0
        if held_l or held_r:
            h = mass_viscosity(h_l, un_l, sqrt(2.0 * pnn_l * h_l), h_r, un_r, sqrt(2.0 * pnn_r * h_r))
            if ((held_l and h > 0.0) or (held_r and h < 0.0)) and _lifts_mass(
                h, h_[i_0], h_[i_b], bn_[i_0], bn_[i_b], cos_[i_0], cos_[i_b], d
            ):
                f = (f[0] - h, f[1], f[2], f[3])
    if dm != NULL and s_l == _CORE and s_r == _CORE:  # beside a dam's staircase: the face's open share
        w = face_weight(dm, i_0, i_b, axis)
        if w < 1.0:
            f = (f[0] * w, f[1] * w, f[2] * w, f[3] * w)
    F[i_f] = f[0]
    F[f_plane + i_f] = f[1]
    F[2 * f_plane + i_f] = f[2]
    F[3 * f_plane + i_f] = f[3]


cdef inline void _faces_row(const double* u, const double* t, const int8_t* st, const int8_t* mv, double* fx,
                            double* fy, Py_ssize_t n_rows, Py_ssize_t n_cols, double dx, double dy,
                            const int64_t[:, ::1] spans, Py_ssize_t r, Py_ssize_t r0, const Dams* dm) noexcept nogil:
    """``face_fluxes`` of row r: its X faces (if r >= r0, the first row of the region) and the Y faces to row r + 1."""
    cdef Py_ssize_t c, c_lo, c_hi
    if r >= r0:
        c_lo = spans[r, 0] - 1 if spans[r, 0] - 1 > 0 else 0
        c_hi = spans[r, 1] if spans[r, 1] < n_cols - 1 else n_cols - 1
        for c in range(c_lo, c_hi):
            _face(u, t, st, mv, fx, n_rows, n_cols, 0, r, c, dx, dm)
    if r < n_rows - 1:
        c_lo, c_hi = pair_span(&spans[0, 0], spans.shape[0], r)
        for c in range(c_lo, c_hi):
            _face(u, t, st, mv, fy, n_rows, n_cols, 1, r, c, dy, dm)


def face_fluxes(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                const int8_t[:, ::1] moving, double[:, :, ::1] FX, double[:, :, ::1] FY, double dx, double dy,
                int64_t[::1] box, const int64_t[:, ::1] spans, *, tuple dams=None):
    """Advective fluxes on all X faces (FX, shape (4, n_rows, n_cols-1)) and Y faces (FY).

    Component 0 is the mass flux, 1, 2, 3 the fluxes of the face-normal,
    tangential and vertical momentum, all per unit face length; the pressure
    acts as a force on each cell (``pressure_force``).  ``dx``, ``dy``: the
    cells' spacing (m; the bed's rise between two cells, ``_lifts_mass``).
    ``dams``: the solver's barriers on faces (``FlowSolver.dams``), None without.
    """
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t n_rows = U.shape[1], n_cols = U.shape[2]
    cdef Py_ssize_t r, r0 = box[0], r1 = box[1]
    cdef Py_ssize_t first = r0 - 1 if r0 - 1 > 0 else 0  # (prange takes its bounds from plain variables)
    cdef const double* u = &U[0, 0, 0]
    cdef const double* t = &T[0, 0, 0]
    cdef const int8_t* st = &status[0, 0]
    cdef const int8_t* mv = &moving[0, 0]
    cdef double* fx = &FX[0, 0, 0]
    cdef double* fy = &FY[0, 0, 0]
    for r in prange(first, r1, nogil=True, schedule="static"):
        _faces_row(u, t, st, mv, fx, fy, n_rows, n_cols, dx, dy, spans, r, r0, dm)


cdef inline void _factor_row(const double* H, const int8_t* st, const double* fx, const double* fy, float* fac,
                             Py_ssize_t n_rows, Py_ssize_t n_cols, double dt, double dx, double dy,
                             const int64_t[:, ::1] spans, Py_ssize_t r) noexcept nogil:
    """The outflow factors of the cells of row r (``limit_outflow``), from the unscaled fluxes."""
    cdef Py_ssize_t c, nx = n_cols - 1
    cdef double f, out
    cdef float f32
    for c in range(spans[r, 0], spans[r, 1]):
        if st[r * n_cols + c] != _CORE:
            f = 1.0
        else:
            out = (
                larger(fx[r * nx + c], 0.0) / dx
                + larger(-fx[r * nx + c - 1], 0.0) / dx
                + larger(fy[r * n_cols + c], 0.0) / dy
                + larger(-fy[(r - 1) * n_cols + c], 0.0) / dy
            ) * dt
            f = H[r * n_cols + c] / out if out > H[r * n_cols + c] else 1.0
        f32 = <float> f
        if f32 > f:
            f32 = nextafterf(f32, 0.0)
        fac[r * n_cols + c] = f32


cdef inline void _scale_row(double* fx, double* fy, const float* fac, Py_ssize_t n_rows, Py_ssize_t n_cols,
                            const int64_t[:, ::1] spans, Py_ssize_t r, Py_ssize_t r1) noexcept nogil:
    """Scale the X faces of row r and the Y faces to row r + 1 by their donors' outflow factors."""
    cdef Py_ssize_t c, k, lo, hi, nx = n_cols - 1
    cdef Py_ssize_t sx = n_rows * nx, sy = (n_rows - 1) * n_cols  # the component strides of FX, FY
    cdef float f32
    for c in range(spans[r, 0], spans[r, 1] - 1):
        f32 = fac[r * n_cols + c] if fx[r * nx + c] > 0.0 else fac[r * n_cols + c + 1]
        if f32 < 1.0:
            for k in range(4):
                fx[k * sx + r * nx + c] *= f32
    if r + 1 < r1:  # the faces between two cells of the region (a face with a cell outside carries nothing)
        lo = spans[r, 0] if spans[r, 0] > spans[r + 1, 0] else spans[r + 1, 0]
        hi = spans[r, 1] if spans[r, 1] < spans[r + 1, 1] else spans[r + 1, 1]
        for c in range(lo, hi):
            f32 = fac[r * n_cols + c] if fy[r * n_cols + c] > 0.0 else fac[(r + 1) * n_cols + c]
            if f32 < 1.0:
                for k in range(4):
                    fy[k * sy + r * n_cols + c] *= f32


def limit_outflow(const double[:, :, ::1] U, const int8_t[:, ::1] status, double[:, :, ::1] FX,
                  double[:, :, ::1] FY, float[:, ::1] factor, double dt, double dx, double dy, int64_t[::1] box,
                  const int64_t[:, ::1] spans):
    """Scale each cell's outflow so that H stays >= 0.

    Where a donor's outflow is scaled, the momentum fluxes of those faces are
    scaled with it; otherwise a draining cell would hand its neighbour the
    momentum of more mass than it sends, and the thin film would speed up.
    ``factor`` is a float32 scratch array (half the memory of float64): each
    factor is rounded down, so the scaled outflow never exceeds H; mass is
    conserved exactly whatever the factor, since a face's one scaled flux
    leaves one cell and enters the other.  The factors are computed from the
    unscaled fluxes first, then each row scales its own faces (X faces of the
    row and Y faces to the next row), so rows run in parallel.
    """
    cdef Py_ssize_t n_rows = U.shape[1], n_cols = U.shape[2]
    cdef Py_ssize_t r, r0 = box[0], r1 = box[1]
    cdef const double* H = &U[_MASS, 0, 0]
    cdef double* fx = &FX[0, 0, 0]
    cdef double* fy = &FY[0, 0, 0]
    cdef float* fac = &factor[0, 0]
    cdef const int8_t* st = &status[0, 0]
    for r in prange(r0, r1, nogil=True, schedule="static"):
        _factor_row(H, st, fx, fy, fac, n_rows, n_cols, dt, dx, dy, spans, r)
    for r in prange(r0, r1, nogil=True, schedule="static"):
        _scale_row(fx, fy, fac, n_rows, n_cols, spans, r, r1)


cdef inline void _mass_row(double* U, const int8_t* st, const double* fx, const double* fy, Py_ssize_t n_rows,
                           Py_ssize_t n_cols, double dt, double dx, double dy, const int64_t[:, ::1] spans,
                           Py_ssize_t r) noexcept nogil:
    """The conservative update of H on the core cells of row r."""
    cdef Py_ssize_t c, i, nx = n_cols - 1
    cdef double h
    cdef double* H = U + _MASS * n_rows * n_cols
    for c in range(spans[r, 0], spans[r, 1]):
        i = r * n_cols + c
        if st[i] == _CORE:
            h = H[i] - dt * ((fx[r * nx + c] - fx[r * nx + c - 1]) / dx + (fy[i] - fy[i - n_cols]) / dy)
            H[i] = h if h > 0.0 else 0.0


cdef double _boundary_outflow(const int8_t[:, ::1] status, const double[:, :, ::1] FX, const double[:, :, ::1] FY,
                              double dx, double dy, int64_t[::1] box, const int64_t[:, ::1] spans) noexcept nogil:
    """The volume rate (m3/s) leaving through the open boundary faces of the region (serial: a fixed order)."""
    cdef Py_ssize_t n_rows = status.shape[0], n_cols = status.shape[1], r, c, c_lo, c_hi
    cdef double out = 0.0
    for r in range(box[0], box[1]):
        c_lo = spans[r, 0] - 1 if spans[r, 0] - 1 > 0 else 0
        c_hi = spans[r, 1] if spans[r, 1] < n_cols - 1 else n_cols - 1
        for c in range(c_lo, c_hi):
            if status[r, c] != _CORE and status[r, c] != _CLOSED:
                out -= FX[0, r, c] * dy
            elif status[r, c + 1] != _CORE and status[r, c + 1] != _CLOSED:
                out += FX[0, r, c] * dy
    for r in range(box[0] - 1 if box[0] - 1 > 0 else 0, box[1] if box[1] < n_rows - 1 else n_rows - 1):
        c_lo, c_hi = pair_span(&spans[0, 0], spans.shape[0], r)
        for c in range(c_lo, c_hi):
            if status[r, c] != _CORE and status[r, c] != _CLOSED:
                out -= FY[0, r, c] * dx
            elif status[r + 1, c] != _CORE and status[r + 1, c] != _CLOSED:
                out += FY[0, r, c] * dx
    return out


def update_mass(double[:, :, ::1] U, const int8_t[:, ::1] status, const double[:, :, ::1] FX,
                const double[:, :, ::1] FY, double dt, double dx, double dy, int64_t[::1] box,
                const int64_t[:, ::1] spans):
    """Conservative update of H; returns the volume rate (m3/s) leaving through open boundaries."""
    cdef Py_ssize_t r
    cdef double out
    with nogil:
        for r in range(box[0], box[1]):
            _mass_row(&U[0, 0, 0], &status[0, 0], &FX[0, 0, 0], &FY[0, 0, 0], U.shape[1], U.shape[2], dt, dx, dy,
                      spans, r)
        out = _boundary_outflow(status, FX, FY, dx, dy, box, spans)
    return out


cdef inline double _pxy(const double* T, Py_ssize_t plane, Py_ssize_t n_cols, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """p_XY of a cell (``_bed.pressure_xy``) from the packed terrain."""
    cdef Py_ssize_t i = r * n_cols + c
    return pressure_xy(T[_PXX * plane + i], T[_PYY * plane + i], T[_BX * plane + i], T[_BY * plane + i],
                       T[_COS * plane + i])


cdef inline double _difference(const double* H, const int8_t* status, const int8_t* rest, Py_ssize_t n_cols,
                               Py_ssize_t r, Py_ssize_t c, Py_ssize_t rm, Py_ssize_t cm, Py_ssize_t rp,
                               Py_ssize_t cp, double d, const Dams* dm, int side_m, int side_p, double w_m,
                               double w_p) noexcept nogil:
    """d H / d(axis) at a cell from its neighbours (rm, cm) and (rp, cp), spacing ``d``.

    Centred, except at a rest-motion interface along the axis (one
    neighbour at rest, ``rest == AT_REST``, the other moving, ``rest == IN_MOTION``) where
    the resting neighbour is lower than the cell: there it is one-sided toward
    the moving neighbour, so the resting side's face neither holds a crest
    that has formed against released mass nor pulls the mass released next
    to it.  A resting neighbour that is higher (a deposit that flow runs
    into) keeps the centred difference: it pushes back on the flow arriving
    at the shock, which otherwise overfills the cells as they stop and
    leaves one-cell notches in the deposit.  At a wall it is one-sided from the inside.

    A closed barrier (``dm``; ``side_m``, ``side_p``: the sides of the two
    neighbours) is a wall; across an open dam the neighbour's value is the
    one the crest lets the cell see (``_bed.across_dam``).  Beside a dam's
    staircase a face open over only a share of it (``w_m``, ``w_p``: the two
    faces' ``_bed.face_weight``) is that share open and the rest a wall: the
    neighbour's value weighs that share, the cell's own the rest.
    """
    cdef Py_ssize_t i = r * n_cols + c, im = rm * n_cols + cm, ip = rp * n_cols + cp
    cdef double own = H[i], a_m, a_p
    cdef bint closed_m = status[im] == _CLOSED or barrier_closed(dm, i, side_m)
    cdef bint closed_p = status[ip] == _CLOSED or barrier_closed(dm, i, side_p)
    cdef int8_t s_m, s_p
    if closed_m != closed_p:  # one-sided from the inside at a wall
        if closed_m and status[ip] == _CORE:
            return w_p * (across_dam(dm, H, i, ip, side_p, H[ip]) - own) / d
        if closed_p and status[im] == _CORE:
            return w_m * (own - across_dam(dm, H, i, im, side_m, H[im])) / d
        return 0.0
    if closed_m:  # between two walls (the mirrors of both sides give 0 too)
        return 0.0
    a_m = across_dam(dm, H, i, im, side_m, neighbour(H, status, n_cols, rm, cm, own))
    a_p = across_dam(dm, H, i, ip, side_p, neighbour(H, status, n_cols, rp, cp, own))
    if dm != NULL:
        a_m = own + w_m * (a_m - own)
        a_p = own + w_p * (a_p - own)
    s_m = rest[im] if status[im] == _CORE else 0
    s_p = rest[ip] if status[ip] == _CORE else 0
    if s_m == _AT_REST and s_p == _IN_MOTION and a_m < own:
        return (a_p - own) / d
    if s_m == _IN_MOTION and s_p == _AT_REST and a_p < own:
        return (own - a_m) / d
    return (a_p - a_m) / (2.0 * d)


cdef inline (double, double) _pressure_force(const double* U, const double* T, const int8_t* status,
                                             const int8_t* rest, Py_ssize_t n_rows, Py_ssize_t n_cols, Py_ssize_t r,
                                             Py_ssize_t c, double dx, double dy, const Dams* dm) noexcept nogil:
    """Horizontal components of the pressure force -d_j P^ij on a cell (m2/s2), P^ij = p_ij H^2.

    Written as ``-(2 p_ij H d_j H + H^2 d_j p_ij)`` with centred differences:
    the force per unit mass is then bounded by the discrete surface slope, so
    a hair-thin margin cell is not pushed with the weight of its thick
    neighbour (a heap below repose stays at rest), while a thin cell against a
    thick deposit is held back by it.  On a closed pile with constant K the
    forces sum to zero exactly.  The coefficients are those at K = 1 (0
    without lateral pressure): the deviatoric part ``(K - 1)`` of a law whose
    K varies acts on the faces (``exchange.deviatoric_exchange``).  A closed
    barrier (``dm``) mirrors the cell's own coefficients, as a wall does.
    """
    cdef Py_ssize_t plane = n_rows * n_cols, i = r * n_cols + c
    cdef const double* H = U + _MASS * plane
    cdef const double* PXX = T + _PXX * plane
    cdef const double* PYY = T + _PYY * plane
    cdef double h = H[i]
    cdef double pxy = _pxy(T, plane, n_cols, r, c)
    # the open shares of the four faces beside a dam's staircase (``_bed.face_weight``; 1 without dams)
    cdef double w_e = face_weight(dm, i, i + 1, 0), w_w = face_weight(dm, i, i - 1, 0)
    cdef double w_n = face_weight(dm, i, i + n_cols, 1), w_s = face_weight(dm, i, i - n_cols, 1)
    cdef double dh_x = _difference(H, status, rest, n_cols, r, c, r, c - 1, r, c + 1, dx, dm, WEST, EAST, w_w, w_e)
    cdef double dh_y = _difference(H, status, rest, n_cols, r, c, r - 1, c, r + 1, c, dy, dm, SOUTH, NORTH, w_s, w_n)
    cdef double pxx = PXX[i]
    cdef double pyy = PYY[i]
    cdef double pxx_e = neighbour(PXX, status, n_cols, r, c + 1, pxx)
    cdef double pxx_w = neighbour(PXX, status, n_cols, r, c - 1, pxx)
    cdef double pyy_n = neighbour(PYY, status, n_cols, r + 1, c, pyy)
    cdef double pyy_s = neighbour(PYY, status, n_cols, r - 1, c, pyy)
    cdef double pxy_e = _pxy(T, plane, n_cols, r, c + 1) if status[i + 1] == _CORE else pxy
    cdef double pxy_w = _pxy(T, plane, n_cols, r, c - 1) if status[i - 1] == _CORE else pxy
    cdef double pxy_n = _pxy(T, plane, n_cols, r + 1, c) if status[i + n_cols] == _CORE else pxy
    cdef double pxy_s = _pxy(T, plane, n_cols, r - 1, c) if status[i - n_cols] == _CORE else pxy
    cdef double w
    if dm != NULL:  # a closed barrier mirrors the cell's own; a face open over a share weighs them (``_difference``)
        w = 0.0 if barrier_closed(dm, i, EAST) else w_e
        pxx_e, pxy_e = pxx + w * (pxx_e - pxx), pxy + w * (pxy_e - pxy)
        w = 0.0 if barrier_closed(dm, i, WEST) else w_w
        pxx_w, pxy_w = pxx + w * (pxx_w - pxx), pxy + w * (pxy_w - pxy)
        w = 0.0 if barrier_closed(dm, i, NORTH) else w_n
        pyy_n, pxy_n = pyy + w * (pyy_n - pyy), pxy + w * (pxy_n - pxy)
        w = 0.0 if barrier_closed(dm, i, SOUTH) else w_s
        pyy_s, pxy_s = pyy + w * (pyy_s - pyy), pxy + w * (pxy_s - pxy)
    cdef double dpxx_x = (pxx_e - pxx_w) / (2.0 * dx)
    cdef double dpxy_x = (pxy_e - pxy_w) / (2.0 * dx)
    cdef double dpxy_y = (pxy_n - pxy_s) / (2.0 * dy)
    cdef double dpyy_y = (pyy_n - pyy_s) / (2.0 * dy)
    cdef double fx = -(2.0 * h * (pxx * dh_x + pxy * dh_y) + h * h * (dpxx_x + dpxy_y))
    cdef double fy = -(2.0 * h * (pxy * dh_x + pyy * dh_y) + h * h * (dpxy_x + dpyy_y))
    return fx, fy


cdef inline (double, double) _onto_bed(double qx, double qy, double qz, double b_x, double b_y) noexcept nogil:
    """Horizontal components of the 3D momentum (qx, qy, qz) turned into the bed's tangent plane."""
    cdef double j2 = 1.0 + b_x * b_x + b_y * b_y
    cdef double normal = (qz - b_x * qx - b_y * qy) / j2  # (M . n) / |n| with n = (-b_x, -b_y, 1)
    cdef double tx = qx + normal * b_x
    cdef double ty = qy + normal * b_y
    cdef double tz = qz - normal
    cdef double kept = tx * tx + ty * ty + tz * tz
    cdef double scale
    if kept <= 0.0:
        return 0.0, 0.0
    scale = sqrt((qx * qx + qy * qy + qz * qz) / kept)
    return tx * scale, ty * scale


cdef inline void _momentum_cell(double* U, const double* T, const int8_t* status, const int8_t* rest,
                                const double* FX, const double* FY, Py_ssize_t n_rows, Py_ssize_t n_cols, double dt,
                                double dx, double dy, Py_ssize_t r, Py_ssize_t c, const Dams* dm) noexcept nogil:
    """The momentum update of one moving cell (``advect_momentum``); raw pointers, as ``_face``."""
    cdef Py_ssize_t plane = n_rows * n_cols, i = r * n_cols + c
    cdef Py_ssize_t nx = n_cols - 1, px = n_rows * (n_cols - 1), py = (n_rows - 1) * n_cols
    cdef Py_ssize_t ix = r * nx + c, iy = r * n_cols + c
    cdef double bx = T[_BX * plane + i]
    cdef double by = T[_BY * plane + i]
    cdef double qx0 = U[_MX * plane + i], qy0 = U[_MY * plane + i]
    cdef double fx = 0.0, fy = 0.0, qx, qy, qz
    if U[_MASS * plane + i] > 0.0:
        fx, fy = _pressure_force(U, T, status, rest, n_rows, n_cols, r, c, dx, dy, dm)
    qx = qx0 + dt * (fx - (FX[px + ix] - FX[px + ix - 1]) / dx - (FY[2 * py + iy] - FY[2 * py + iy - n_cols]) / dy)
    qy = qy0 + dt * (fy - (FX[2 * px + ix] - FX[2 * px + ix - 1]) / dx - (FY[py + iy] - FY[py + iy - n_cols]) / dy)
    qz = bx * qx0 + by * qy0 + dt * (
        bx * fx + by * fy - (FX[3 * px + ix] - FX[3 * px + ix - 1]) / dx
        - (FY[3 * py + iy] - FY[3 * py + iy - n_cols]) / dy
    )
    qx, qy = _onto_bed(qx, qy, qz, bx, by)
    qx, qy = barrier_reaction(qx, qy, dm, status, n_cols, i, bx, by)
    U[_MX * plane + i] = qx
    U[_MY * plane + i] = qy


cdef inline void _momentum_row(double* u, const double* t, const int8_t* st, const int8_t* mv, const int8_t* rs,
                               const double* fx, const double* fy, Py_ssize_t n_rows, Py_ssize_t n_cols, double dt,
                               double dx, double dy, const int64_t[:, ::1] spans, Py_ssize_t r,
                               const Dams* dm) noexcept nogil:
    """``advect_momentum`` on the moving core cells of row r."""
    cdef Py_ssize_t c
    for c in range(spans[r, 0], spans[r, 1]):
        if st[r * n_cols + c] != _CORE or mv[r * n_cols + c] == 0:
            continue
        _momentum_cell(u, t, st, rs, fx, fy, n_rows, n_cols, dt, dx, dy, r, c, dm)


def advect_momentum(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                    const int8_t[:, ::1] moving, const int8_t[:, ::1] rest, const double[:, :, ::1] FX,
                    const double[:, :, ::1] FY, double dt, double dx, double dy, int64_t[::1] box,
                    const int64_t[:, ::1] spans, *, tuple dams=None):
    """Momentum after the fluxes and the pressure force; cells at rest among cells at rest keep zero.

    ``dams``: the solver's barriers on faces (``FlowSolver.dams``), None without.
    """
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t n_rows = U.shape[1], n_cols = U.shape[2]
    cdef Py_ssize_t r, r0 = box[0], r1 = box[1]
    cdef double* u = &U[0, 0, 0]
    for r in prange(r0, r1, nogil=True, schedule="static"):
        _momentum_row(u, &T[0, 0, 0], &status[0, 0], &moving[0, 0], &rest[0, 0], &FX[0, 0, 0], &FY[0, 0, 0],
                      n_rows, n_cols, dt, dx, dy, spans, r, dm)


def flux_stage(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
               const int8_t[:, ::1] moving, const int8_t[:, ::1] rest, double[:, :, ::1] FX, double[:, :, ::1] FY,
               float[:, ::1] factor, const double[:, ::1] mu, table, tuple law, bint exchange, double dt, double dx,
               double dy, int64_t[::1] box, const int64_t[:, ::1] spans, int threads, *, tuple dams=None):
    """One forward-Euler stage of the fluxes and pressure, in place, in one parallel region; the outflow rate (m3/s).

    The same work as ``face_fluxes``, ``limit_outflow``, the capped
    ``exchange.deviatoric_exchange`` (if ``exchange``; ``law`` and
    ``table`` as it takes them), ``advect_momentum`` and ``update_mass``
    one after the other, with the same results, in five loops over the
    rows shared among ``threads`` OpenMP threads (1: serial), each starting
    when all rows of the last are done: the faces; the outflow factors; the
    scaling of each row's faces with their exchange; the momentum; the mass.  One team of threads for
    the whole stage instead of one per kernel: waking the threads costs
    more than the kernels' own work on a small flow.  ``dams``: the
    solver's barriers on faces (``FlowSolver.dams``), None without.
    """
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Law lw
    cdef Faces ex, ey
    cdef Py_ssize_t n_rows = U.shape[1], n_cols = U.shape[2]
    cdef Py_ssize_t r, r0 = box[0], r1 = box[1]
    cdef Py_ssize_t first = r0 - 1 if r0 - 1 > 0 else 0
    cdef double* u = &U[0, 0, 0]
    cdef const double* t = &T[0, 0, 0]
    cdef const int8_t* st = &status[0, 0]
    cdef const int8_t* mv = &moving[0, 0]
    cdef const int8_t* rs = &rest[0, 0]
    cdef double* fx = &FX[0, 0, 0]
    cdef double* fy = &FY[0, 0, 0]
    cdef float* fac = &factor[0, 0]
    cdef const int64_t* sp = &spans[0, 0]
    if exchange:
        lw = law_of(law, table)
        faces_of_state(u, t, &mu[0, 0], st, n_rows, n_cols, dx, dy, &ex, &ey)
    if threads < 1:
        threads = 1
    with nogil, parallel(num_threads=threads):
        for r in prange(first, r1, schedule="static"):
            _faces_row(u, t, st, mv, fx, fy, n_rows, n_cols, dx, dy, spans, r, r0, dm)
        for r in prange(r0, r1, schedule="static"):
            _factor_row(u + _MASS * n_rows * n_cols, st, fx, fy, fac, n_rows, n_cols, dt, dx, dy, spans, r)
        for r in prange(r0, r1, schedule="static"):
            _scale_row(fx, fy, fac, n_rows, n_cols, spans, r, r1)
            if exchange:  # on the faces row r has just scaled (it reads the state, not the fluxes)
                exchange_row(&ex, &ey, &lw, mv, fx, fy, sp, n_rows, r, dt, dm)
        for r in prange(r0, r1, schedule="static"):
            _momentum_row(u, t, st, mv, rs, fx, fy, n_rows, n_cols, dt, dx, dy, spans, r, dm)
        for r in prange(r0, r1, schedule="static"):
            _mass_row(u, st, fx, fy, n_rows, n_cols, dt, dx, dy, spans, r)
    return _boundary_outflow(status, FX, FY, dx, dy, box, spans)


def max_threads():
    """The OpenMP threads a parallel loop may use (``OMP_NUM_THREADS``; 1 where the kernels are built serial)."""
    return _max_threads()


def pressure_forces(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                    const int8_t[:, ::1] moving, const int8_t[:, ::1] rest, double dx, double dy, int64_t[::1] box,
                    double[:, :, ::1] out, *, tuple dams=None):
    """The pressure force (fx, fy) of every wet, moving core cell of ``box`` into ``out`` (2, rows, cols), m2/s2.

    For the face solve of the opt-in exchange (``exchange.deviatoric_exchange_solved``), which needs
    the forces of the stage before its own update; other cells are left as they are.
    """
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t r, c
    cdef double fx, fy
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(box[2], box[3]):
                if status[r, c] == _CORE and U[_MASS, r, c] > 0.0 and moving[r, c] != 0:
                    fx, fy = _pressure_force(&U[0, 0, 0], &T[0, 0, 0], &status[0, 0], &rest[0, 0], U.shape[1],
                                             U.shape[2], r, c, dx, dy, dm)
                    out[0, r, c] = fx
                    out[1, r, c] = fy

# Python-level access to the cell helpers above, for their unit tests (tests/test_kernels.py).
def onto_bed(double qx, double qy, double qz, double b_x, double b_y):
    """:func:`_onto_bed` from Python: (qx, qy) of the 3D momentum turned into the bed's tangent plane."""
    return _onto_bed(qx, qy, qz, b_x, b_y)


def wall_reaction_of(double qx, double qy, const int8_t[:, ::1] status, Py_ssize_t r, Py_ssize_t c):
    """``_bed.wall_reaction`` from Python: a cell's horizontal vector less its components into closed faces."""
    return wall_reaction(qx, qy, &status[0, 0], status.shape[1], r * status.shape[1] + c)


def pressure_force_at(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                      const int8_t[:, ::1] rest, Py_ssize_t r, Py_ssize_t c, double dx, double dy, *,
                      tuple dams=None):
    """:func:`_pressure_force` from Python: the pressure force (fx, fy) on cell (r, c) (m2/s2)."""
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    return _pressure_force(&U[0, 0, 0], &T[0, 0, 0], &status[0, 0], &rest[0, 0], U.shape[1], U.shape[2], r, c, dx, dy,
                           dm)


def pxy_at(const double[:, :, ::1] T, Py_ssize_t r, Py_ssize_t c):
    """:func:`_pxy` from Python: p_XY of cell (r, c)."""
    return _pxy(&T[0, 0, 0], T.shape[1] * T.shape[2], T.shape[2], r, c)


def off_normal_of(double qx, double qy, double nx, double ny, double bx, double by):
    """``_bed.off_normal`` from Python: the nearest vector to (qx, qy) in the bed metric with nothing across n."""
    return off_normal(qx, qy, nx, ny, bx, by)


def cone_projection_of(double qx, double qy, const double[::1] nx, const double[::1] ny, double bx, double by):
    """``_bed.cone_projection`` from Python: the nearest vector (bed metric) along none of the normals (nx, ny)."""
    if nx.shape[0] != ny.shape[0]:
        raise ValueError("nx and ny must have the same length")
    return cone_projection(qx, qy, &nx[0], &ny[0], nx.shape[0], bx, by)


def barrier_reaction_of(double qx, double qy, tuple dams, const int8_t[:, ::1] status, Py_ssize_t r, Py_ssize_t c,
                        double bx, double by):
    """``_bed.barrier_reaction`` from Python: (qx, qy) of cell (r, c) less what it carries across its walls and closed dams."""
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    return barrier_reaction(qx, qy, dm, &status[0, 0], status.shape[1], r * status.shape[1] + c, bx, by)


def over_crest(tuple dams, const double[:, ::1] H, const double[:, ::1] pn, const double[:, ::1] pt,
               const double[:, ::1] pnt, int axis, Py_ssize_t r, Py_ssize_t c, double un_l, double ut_l, double un_r,
               double ut_r):
    """:func:`_over_crest` from Python: the mass flux over the dam face east (``axis`` 0) or north (1) of (r, c)."""
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t n_cols = H.shape[1], i_0 = r * n_cols + c, i_b = i_0 + (1 if axis == 0 else n_cols)
    if dm == NULL:
        raise ValueError("over_crest needs dams")
    return _over_crest(dm, &H[0, 0], &pn[0, 0], &pt[0, 0], (&pnt[0, 0])[i_0], (&pnt[0, 0])[i_b], H.shape[0] * n_cols,
                       axis, i_0, i_b, un_l, ut_l, un_r, ut_r)


def face_weight_of(tuple dams, Py_ssize_t r, Py_ssize_t c, Py_ssize_t rb, Py_ssize_t cb, int axis):
    """``_bed.face_weight`` from Python: the open share of the face between cells (r, c) and (rb, cb) along ``axis``."""
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t n_cols = dm.n_cols if dm != NULL else 0
    return face_weight(dm, r * n_cols + c, rb * n_cols + cb, axis)
