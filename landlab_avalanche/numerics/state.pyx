# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Operations on the whole state: saving and averaging stages, the thin-layer rule, sums, peaks, field sync.

Compiled with Cython at install (``setup.py``); the kernels take the
packed state ``U`` (3, rows, cols) and terrain ``T`` (5, rows, cols), the
node states, and the region (``box`` and its row ``spans``) of
``numerics.wet_region``.
"""
from libc.math cimport isnan, sqrt
from libc.stdint cimport int8_t, int64_t, uint64_t

from ._bed cimport EAST, NORTH, bed_norm

import numpy as np

from .codes import B_X, B_Y, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y

cdef int8_t _CORE = CORE
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _BX = B_X, _BY = B_Y, _COS = COS_BETA


def save_state(double[:, :, ::1] U, double[:, :, ::1] U0, int64_t[::1] box, int64_t[:, ::1] spans):
    """Copy the state of the cells in the region (the start of a Heun step)."""
    cdef Py_ssize_t r, c, k
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                for k in range(3):
                    U0[k, r, c] = U[k, r, c]


def heun_average(double[:, :, ::1] U, double[:, :, ::1] U0, const int8_t[:, ::1] status, int64_t[::1] box,
                 int64_t[:, ::1] spans):
    """Second-order SSP Runge-Kutta combination U = (U0 + U) / 2 on core cells."""
    cdef Py_ssize_t r, c, k
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                if status[r, c] == _CORE:
                    for k in range(3):
                        U[k, r, c] = 0.5 * (U0[k, r, c] + U[k, r, c])


def any_momentum(const double[:, :, ::1] U, int64_t[::1] box, int64_t[:, ::1] spans):
    """True if any cell in the region has momentum (the flow has not stopped)."""
    cdef Py_ssize_t r, c
    for r in range(box[0], box[1]):
        for c in range(spans[r, 0], spans[r, 1]):
            if U[_MX, r, c] != 0.0 or U[_MY, r, c] != 0.0:
                return True
    return False


def fields_in_sync(const double[:, :] h, const double[:, :] u, const double[:, :] v, const double[:, :, ::1] U,
                   const double[:, :, ::1] T):
    """True if the fields h, u, v (2-D views) are exactly what the state H, Q gives.

    The component writes h = H cos(beta) and u = Q / H after each call; any
    other value means a user or another component changed a field, and the
    state must be read back from the fields.  (Keeping copies of the fields
    instead would cost three arrays.)
    """
    cdef Py_ssize_t r, c
    cdef double big_h
    for r in range(U.shape[1]):
        for c in range(U.shape[2]):
            big_h = U[_MASS, r, c]
            if h[r, c] != big_h * T[_COS, r, c]:
                return False
            if big_h > 0.0:
                if u[r, c] != U[_MX, r, c] / big_h or v[r, c] != U[_MY, r, c] / big_h:
                    return False
            elif u[r, c] != 0.0 or v[r, c] != 0.0:
                return False
    return True


def checksum(z):
    """A 64-bit FNV-1a hash of the bit patterns of a float64 array (detects a changed DEM)."""
    cdef const uint64_t[::1] bits = np.ascontiguousarray(z, dtype=np.float64).ravel().view(np.uint64)
    cdef uint64_t value = 14695981039346656037ULL
    cdef uint64_t prime = 1099511628211ULL
    cdef Py_ssize_t i
    for i in range(bits.shape[0]):
        value = (value ^ bits[i]) * prime
    return np.uint64(value)


def zero_thin_layers(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status, double thin_layer,
                     int64_t[::1] box, int64_t[:, ::1] spans):
    """Below the thin-layer depth (and outside the core) the momentum, hence the velocity, is zero.

    Returns True if it zeroed any momentum (the CFL rate may then have changed).
    """
    cdef Py_ssize_t r, c
    cdef bint changed = False
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                if status[r, c] != _CORE or U[_MASS, r, c] * T[_COS, r, c] < thin_layer or U[_MASS, r, c] <= 0.0:
                    if U[_MX, r, c] != 0.0 or U[_MY, r, c] != 0.0:
                        changed = True
                    U[_MX, r, c] = 0.0
                    U[_MY, r, c] = 0.0
    return changed


def momentum_energy(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status,
                    int64_t[::1] box, int64_t[:, ::1] spans):
    """Sum over wet core cells of H |u|^2 (m3/s2 per unit area), |u| the bed-parallel speed."""
    cdef Py_ssize_t r, c
    cdef double total = 0.0, norm
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                if status[r, c] == _CORE and U[_MASS, r, c] > 0.0:
                    norm = bed_norm(U[_MX, r, c], U[_MY, r, c], T[_BX, r, c], T[_BY, r, c])
                    total += norm * norm / U[_MASS, r, c]
    return total


def update_peaks(const double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status, double density,
                 double threshold, double time, double[:, :] max_h, double[:, :] max_speed,
                 double[:, :] max_pressure, double[:, :] arrival, int64_t[::1] box, int64_t[:, ::1] spans):
    """Raise the peak thickness (m), speed (m/s) and dynamic pressure rho |u|^2 (Pa) where exceeded.

    Speed and pressure count only where the thickness is at least ``threshold`` (m);
    so does the first arrival: ``arrival`` (s) takes ``time`` where it is still NaN.
    """
    cdef Py_ssize_t r, c
    cdef double H, h, ux, uy, uz, speed2
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                H = U[_MASS, r, c]
                if status[r, c] != _CORE or H <= 0.0:
                    continue
                h = H * T[_COS, r, c]
                ux = U[_MX, r, c] / H
                uy = U[_MY, r, c] / H
                uz = T[_BX, r, c] * ux + T[_BY, r, c] * uy
                speed2 = ux * ux + uy * uy + uz * uz
                if h > max_h[r, c]:
                    max_h[r, c] = h
                if h < threshold:
                    continue
                if isnan(arrival[r, c]):
                    arrival[r, c] = time
                if speed2 > max_speed[r, c] * max_speed[r, c]:
                    max_speed[r, c] = sqrt(speed2)
                if density * speed2 > max_pressure[r, c]:
                    max_pressure[r, c] = density * speed2


def write_fields(const double[:, :, ::1] U, const double[:, :, ::1] T, double[:, :] h, double[:, :] u,
                 double[:, :] v, double[:, :] speed, bint state=True):
    """The fields from the state in one pass: h = H cos(beta) (m), u = Q / H (m/s, 0 where dry), and the speed.

    The speed is that of the bed-parallel velocity, ``sqrt(u^2 + v^2 + u_z^2)``
    with ``u_z = b_X u + b_Y v`` (m/s). Without ``state`` only the speed is
    written, from the fields u and v as they are.
    """
    cdef Py_ssize_t r, c
    cdef double H, ux, uy, uz
    with nogil:
        for r in range(U.shape[1]):
            for c in range(U.shape[2]):
                if state:
                    H = U[_MASS, r, c]
                    h[r, c] = H * T[_COS, r, c]
                    if H > 0.0:
                        u[r, c] = U[_MX, r, c] / H
                        v[r, c] = U[_MY, r, c] / H
                    else:
                        u[r, c] = 0.0
                        v[r, c] = 0.0
                ux = u[r, c]
                uy = v[r, c]
                uz = T[_BX, r, c] * ux + T[_BY, r, c] * uy
                speed[r, c] = sqrt(ux * ux + uy * uy + uz * uz)


def close_barriers(const double[:, :, ::1] U, tuple dams, const int64_t[:, ::1] faces):
    """Close or open every dam face for the next sub-step (``numerics.dams``); returns how many are closed.

    ``dams`` is the solver's ``(barrier, sill, normal)`` (``FlowSolver.dams``) and
    ``faces`` its dam faces, (flat index of the west or south cell, 0 for an
    X face or 1 for a Y face).  A face is closed (bit ``1 << side`` of both
    cells' barrier bytes) while the H of each of its two cells is at or
    below that cell's sill, i.e. the flow's surface on both sides is at or
    below the crest; otherwise it is open.
    """
    cdef unsigned char[:, ::1] barrier = dams[0]
    cdef const double[:, :, ::1] sill = dams[1]
    cdef Py_ssize_t n_cols = U.shape[2], k, i, j, side, r_a, c_a, r_b, c_b
    cdef unsigned char bit_a, bit_b
    cdef Py_ssize_t closed = 0
    for k in range(faces.shape[0]):
        i = faces[k, 0]
        side = EAST if faces[k, 1] == 0 else NORTH
        j = i + 1 if faces[k, 1] == 0 else i + n_cols
        r_a, c_a, r_b, c_b = i // n_cols, i % n_cols, j // n_cols, j % n_cols
        bit_a, bit_b = 1 << side, 1 << (side + 2)
        if U[_MASS, r_a, c_a] <= sill[side, r_a, c_a] and U[_MASS, r_b, c_b] <= sill[side + 2, r_b, c_b]:
            barrier[r_a, c_a] |= bit_a
            barrier[r_b, c_b] |= bit_b
            closed += 1
        else:
            barrier[r_a, c_a] &= ~bit_a
            barrier[r_b, c_b] &= ~bit_b
    return closed
