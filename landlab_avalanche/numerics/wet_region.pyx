# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""The wet region the kernels work on, and the CFL rate of the state.

Compiled with Cython at install (``setup.py``).
"""
from libc.math cimport fabs, sqrt
from libc.stdint cimport int8_t, int64_t

from .._compare cimport larger, smaller

from .codes import CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, P_XX, P_YY, WET_HALO

cdef int8_t _CORE = CORE
cdef Py_ssize_t _HALO = WET_HALO
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _COS = COS_BETA, _PXX = P_XX, _PYY = P_YY


cdef inline double _wave_rate(double h, double qx, double qy, double pxx, double pyy, double k_sup, double dx,
                              double dy) noexcept nogil:
    """Wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY`` of one wet cell (1/s)."""
    cdef double ax = fabs(qx / h) + sqrt(2.0 * k_sup * pxx * h)
    cdef double ay = fabs(qy / h) + sqrt(2.0 * k_sup * pyy * h)
    return ax / dx + ay / dy


cdef inline double _acceleration_rate(double cos_beta, double g, double cfl, double dx, double dy) noexcept nogil:
    """Acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))`` (1/s).

    It grows with the slope, so the steepest wet cell (smallest cos(beta))
    gives the largest over the wet cells, to the last bit.
    """
    cdef double s2 = 1.0 - cos_beta * cos_beta
    cdef double sin_beta = sqrt(s2 if s2 > 0.0 else 0.0)
    return sqrt(cfl * g * sin_beta / (dx if dx < dy else dy))


def track_wet_region(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                     int8_t[:, ::1] moving, int8_t[:, ::1] rest, double[:, :, ::1] FX, double[:, :, ::1] FY,
                     double g, double k_sup, double cfl, double dx, double dy, int64_t[::1] box,
                     int64_t[:, ::1] spans, int64_t[:, ::1] row_wet):
    """Fit the region the kernels work on to the wet core cells plus ``WET_HALO`` cells; (any wet, CFL rate).

    The region is a span of columns ``spans[r] = [c0, c1)`` for each row r
    of ``box`` = [r0, r1, c0, c1) (its rows, and the columns the spans
    reach): the cells within ``WET_HALO`` cells (along rows, columns and
    diagonals) of a wet cell.  The kernels loop over the spans only, so their
    cost follows the cells the flow covers, whatever its direction across
    the grid (a bounding box would hold a diagonal path's whole square).
    Rows of the box without a span hold the empty span (0, 0).  Only the
    current region is scanned: within a step no mass leaves it.  Cells that
    drop out of the region are dry; their state of motion and face fluxes
    are cleared so that nothing stale is read from outside it later.
    ``row_wet`` (rows, 2) is scratch.  The same pass over the wet cells
    gives ``cfl_rate`` of the state (arguments as there), which the
    sub-step needs next.
    """
    cdef Py_ssize_t n_rows = U.shape[1], n_cols = U.shape[2]
    cdef Py_ssize_t r, c, k, lo, hi, r_lo = n_rows, r_hi = -1, n0, n1, new0, new1, c_min = n_cols, c_max = 0
    cdef Py_ssize_t old_r0 = box[0], old_r1 = box[1], first, last
    cdef double rate = 0.0, cos_min = 1.0
    with nogil:
        for r in range(old_r0, old_r1):  # the wet columns of each row
            lo = n_cols
            hi = -1
            for c in range(spans[r, 0], spans[r, 1]):
                if U[_MASS, r, c] > 0.0 and status[r, c] == _CORE:
                    if c < lo:
                        lo = c
                    if c > hi:
                        hi = c
                    rate = larger(rate, _wave_rate(U[_MASS, r, c], U[_MX, r, c], U[_MY, r, c], T[_PXX, r, c],
                                                    T[_PYY, r, c], k_sup, dx, dy))
                    cos_min = smaller(cos_min, T[_COS, r, c])
            row_wet[r, 0] = lo
            row_wet[r, 1] = hi
            if hi >= 0:
                if r < r_lo:
                    r_lo = r
                if r > r_hi:
                    r_hi = r
        if r_hi < 0:
            n0 = 0
            n1 = 0
        else:
            rate = larger(rate, _acceleration_rate(cos_min, g, cfl, dx, dy))
            n0 = r_lo - _HALO if r_lo - _HALO > 0 else 0
            n1 = r_hi + 1 + _HALO if r_hi + 1 + _HALO < n_rows else n_rows
        first = (old_r0 if old_r0 < n0 else n0) if n1 > n0 else old_r0
        last = old_r1 if old_r1 > n1 else n1
        for r in range(first, last):
            new0 = 0
            new1 = 0
            if n0 <= r < n1:  # the wet columns of the rows within WET_HALO, widened by WET_HALO
                lo = n_cols
                hi = -1
                for k in range(r - _HALO if r - _HALO > old_r0 else old_r0,
                               r + _HALO + 1 if r + _HALO + 1 < old_r1 else old_r1):
                    if row_wet[k, 1] >= 0:
                        if row_wet[k, 0] < lo:
                            lo = row_wet[k, 0]
                        if row_wet[k, 1] > hi:
                            hi = row_wet[k, 1]
                if hi >= 0:
                    new0 = lo - _HALO if lo - _HALO > 0 else 0
                    new1 = hi + 1 + _HALO if hi + 1 + _HALO < n_cols else n_cols
                    if new0 < c_min:
                        c_min = new0
                    if new1 > c_max:
                        c_max = new1
            if old_r0 <= r < old_r1:  # clear the cells that leave the region
                for c in range(spans[r, 0], spans[r, 1]):
                    if new0 <= c < new1:
                        continue
                    moving[r, c] = 0
                    rest[r, c] = 0
                    for k in range(FX.shape[0]):
                        if c < n_cols - 1:
                            FX[k, r, c] = 0.0
                        if c > 0:
                            FX[k, r, c - 1] = 0.0
                        if r < n_rows - 1:
                            FY[k, r, c] = 0.0
                        if r > 0:
                            FY[k, r - 1, c] = 0.0
            spans[r, 0] = new0
            spans[r, 1] = new1
        box[0] = n0
        box[1] = n1
        if n1 > n0:
            box[2] = c_min
            box[3] = c_max
        else:
            box[2] = 0
            box[3] = 0
    return r_hi >= 0, rate


def cfl_rate(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status, double g,
             double k_sup, double cfl, double dx, double dy, int64_t[::1] box, int64_t[:, ::1] spans):
    """Rate (1/s) whose inverse times ``cfl`` is the stable step, over wet core cells.

    The larger of the wave-speed rate ``(|u^X| + c_X) / dX + (|u^Y| + c_Y) / dY``
    and the acceleration rate ``sqrt(cfl * g sin(beta) / min(dX, dY))``, which
    keeps a mass starting from rest (or without pressure waves) from crossing
    more than a fraction ``cfl`` of a cell in one step.

    The pressure wave speeds ``c_X = sqrt(2 k_sup p_XX H)`` take K = ``k_sup``,
    the largest value the earth-pressure law can reach, times the cells'
    coefficients at K = 1 (``PXX``, ``PYY``), not the cell's current K: with a
    small strain-rate regularisation K switches between its active and
    passive values (a factor of about 20) from one stage to the next, and a
    step sized by the active K is then unstable.  The step therefore needs
    no evaluation of the law, only the velocities.
    """
    cdef Py_ssize_t r, c
    cdef double rate = 0.0, cos_min = 1.0
    cdef bint wet = False
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                if status[r, c] == _CORE and U[_MASS, r, c] > 0.0:
                    rate = larger(rate, _wave_rate(U[_MASS, r, c], U[_MX, r, c], U[_MY, r, c], T[_PXX, r, c],
                                                    T[_PYY, r, c], k_sup, dx, dy))
                    cos_min = smaller(cos_min, T[_COS, r, c])
                    wet = True
    if wet:
        return larger(rate, _acceleration_rate(cos_min, g, cfl, dx, dy))
    return rate
