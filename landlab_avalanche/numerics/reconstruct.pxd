# The limited reconstruction for the compiled kernels (see reconstruct.pyx for the Python-level functions).
from .._compare cimport larger, smaller

cdef inline double limiter_theta() noexcept nogil:
    """Limiter parameter theta of the generalized minmod slope (reconstruct.LIMITER_THETA)."""
    return 1.5


cdef inline double minmod3(double a, double b, double c) noexcept nogil:
    """Smallest-magnitude argument when all three share a sign, else 0."""
    if a > 0.0 and b > 0.0 and c > 0.0:
        return smaller(a, smaller(b, c))
    if a < 0.0 and b < 0.0 and c < 0.0:
        return larger(a, larger(b, c))
    return 0.0


cdef inline double limited_slope(double q_minus, double q_center, double q_plus) noexcept nogil:
    """Generalized minmod slope (per cell, not per metre) of three consecutive values."""
    cdef double theta = limiter_theta()
    return minmod3(theta * (q_center - q_minus), 0.5 * (q_plus - q_minus), theta * (q_plus - q_center))
