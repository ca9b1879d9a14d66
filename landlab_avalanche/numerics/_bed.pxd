# Per-cell vector helpers of the compiled (Cython) kernels: the same arithmetic as numerics.cells.
from libc.math cimport sqrt


cdef inline double bed_norm(double qx, double qy, double b_x, double b_y) noexcept nogil:
    """Magnitude of a bed-parallel vector from its horizontal components (bed metric)."""
    cdef double q_z = b_x * qx + b_y * qy
    return sqrt(qx * qx + qy * qy + q_z * q_z)
