# Per-cell vector helpers of the compiled (Cython) kernels: the same arithmetic as numerics.cells.
cimport cython
from libc.math cimport sqrt


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double bed_norm(double qx, double qy, double b_x, double b_y) noexcept nogil:
    """Magnitude of a bed-parallel vector from its horizontal components (bed metric)."""
    cdef double q_z = b_x * qx + b_y * qy
    return sqrt(qx * qx + qy * qy + q_z * q_z)


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double bed_pull(double h, double g, double cos_beta) noexcept nogil:
    """Factor of the downslope pull of gravity along -grad b: -h g cos^2(beta)."""
    return -h * g * cos_beta * cos_beta


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline (double, double) wall_reaction(double qx, double qy, const signed char[:, ::1] status, Py_ssize_t r,
                                           Py_ssize_t c) noexcept nogil:
    """A horizontal vector (momentum or force) of a cell less its components into closed faces (numerics.cells)."""
    if (qx > 0.0 and status[r, c + 1] == 4) or (qx < 0.0 and status[r, c - 1] == 4):
        qx = 0.0
    if (qy > 0.0 and status[r + 1, c] == 4) or (qy < 0.0 and status[r - 1, c] == 4):
        qy = 0.0
    return qx, qy


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double bed_dot(double p_n, double p_t, double q_n, double q_t, double b_n, double b_t) noexcept nogil:
    """Scalar product on the bed (metric G = I + b b^T) of two bed vectors given by horizontal components."""
    return p_n * q_n + p_t * q_t + (b_n * p_n + b_t * p_t) * (b_n * q_n + b_t * q_t)


cdef inline double larger(double a, double b) noexcept nogil:
    """``max(a, b)`` as Python and numba take it: ``b`` only if it is larger."""
    return b if b > a else a


cdef inline double smaller(double a, double b) noexcept nogil:
    """``min(a, b)`` as Python and numba take it: ``b`` only if it is smaller."""
    return b if b < a else a
