# The central-upwind flux for the compiled kernels (fluxes.pyx documents it and wraps it for Python).
from .._compare cimport larger, smaller


cdef inline (double, double) one_sided_speeds(double un_l, double c_l, double un_r, double c_r) noexcept nogil:
    """The one-sided local speeds (a+, a-) of a face from the sides' normal velocities and wave speeds."""
    return larger(larger(un_l + c_l, un_r + c_r), 0.0), smaller(smaller(un_l - c_l, un_r - c_r), 0.0)


cdef inline (double, double, double, double) central_upwind(
    double h_l, double un_l, double ut_l, double uz_l, double c_l, double h_r, double un_r, double ut_r, double uz_r,
    double c_r,
) noexcept nogil:
    """Central-upwind advective flux at one face: mass, then normal, tangential and vertical momentum."""
    cdef double a_plus, a_minus
    a_plus, a_minus = one_sided_speeds(un_l, c_l, un_r, c_r)
    cdef double spread = a_plus - a_minus
    cdef double w, ql_n, qr_n
    if spread <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    w = a_plus * a_minus / spread
    ql_n = h_l * un_l
    qr_n = h_r * un_r
    return (
        (a_plus * ql_n - a_minus * qr_n) / spread + w * (h_r - h_l),
        (a_plus * ql_n * un_l - a_minus * qr_n * un_r) / spread + w * (qr_n - ql_n),
        (a_plus * ql_n * ut_l - a_minus * qr_n * ut_r) / spread + w * (h_r * ut_r - h_l * ut_l),
        (a_plus * ql_n * uz_l - a_minus * qr_n * uz_r) / spread + w * (h_r * uz_r - h_l * uz_l),
    )


cdef inline double mass_viscosity(double h_l, double un_l, double c_l, double h_r, double un_r,
                                  double c_r) noexcept nogil:
    """The numerical viscosity's part of ``central_upwind``'s mass flux, ``a+ a- / (a+ - a-) (h_r - h_l)``."""
    cdef double a_plus, a_minus
    a_plus, a_minus = one_sided_speeds(un_l, c_l, un_r, c_r)
    if a_plus - a_minus <= 0.0:
        return 0.0
    return a_plus * a_minus / (a_plus - a_minus) * (h_r - h_l)
