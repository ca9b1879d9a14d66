# The earth-pressure laws of physics.earth_pressure for the compiled kernels (module docstring there for the equations).
cimport cython
from libc.math cimport M_PI, asin, sqrt

from .._compare cimport larger, smaller

cdef extern from *:
    """
    #define LANDLAB_AVALANCHE_SH_DEAD_BAND 1e-9
    """
    #: Strain rates (1/s) smaller in magnitude than this count as zero (active state) in Savage-Hutter
    #: (``earth_pressure.SH_DEAD_BAND``): it keeps round-off in a zero strain rate from flipping the state.
    const double SAVAGE_HUTTER_DEAD_BAND "LANDLAB_AVALANCHE_SH_DEAD_BAND"


cdef inline double ratio_k(double num, double den, double k_min, double k_max) noexcept nogil:
    """num / den clipped to [k_min, k_max]; k_max where den <= 0, k_min where num <= 0."""
    if den <= 0.0:
        return k_max
    if num <= 0.0:
        return k_min
    return smaller(larger(num / den, k_min), k_max)


cdef inline double cohesive_upsilon(double upsilon, double cohesion_ratio, double upsilon_max) noexcept nogil:
    """upsilon (1 + c cot(phi) / P), capped at ``upsilon_max``; ``cohesion_ratio`` = c cot(phi) / P (-)."""
    return smaller(upsilon * (1.0 + cohesion_ratio), upsilon_max)


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double upsilon_of_shape(double gd_xx, double gd_yy, double gd_xy, double gd_zz, double norm2,
                                    const double* table, Py_ssize_t n, double cohesion_ratio,
                                    double upsilon_max) noexcept nogil:
    """upsilon at the Lode angle of the strain-rate shape (``table``, ``n`` values uniform in it), with cohesion."""
    cdef double det = gd_zz * (gd_xx * gd_yy - gd_xy * gd_xy)
    cdef double e3 = det / (norm2 * sqrt(norm2))
    cdef double lode = asin(smaller(larger(e3 / (2.0 / (3.0 * sqrt(3.0))), -1.0), 1.0)) / 3.0
    cdef double pos = (lode / (M_PI / 6.0) + 1.0) * 0.5 * (n - 1)
    cdef Py_ssize_t i = <Py_ssize_t> pos
    cdef double w, upsilon
    if i > n - 2:
        i = n - 2
    w = pos - i
    upsilon = (1.0 - w) * table[i] + w * table[i + 1]
    if cohesion_ratio > 0.0:
        upsilon = cohesive_upsilon(upsilon, cohesion_ratio, upsilon_max)
    return upsilon


cdef inline (double, double) yield_criterion_k(double gd_xx, double gd_yy, double gd_xy, const double* table,
                                               Py_ssize_t n, double gamma0, double k_min, double k_max,
                                               double cohesion_ratio, double upsilon_max) noexcept nogil:
    """K_x, K_y of the yield-criterion law for one cell (strain rates 1/s; ``cohesion_ratio`` c cot(phi) / P)."""
    cdef double gd_zz = -(gd_xx + gd_yy)
    cdef double norm2 = 0.5 * (gd_xx * gd_xx + gd_yy * gd_yy + gd_zz * gd_zz + 2.0 * gd_xy * gd_xy)
    cdef double upsilon, scale, den
    if norm2 <= 1e-12 * gamma0 * gamma0:
        return 1.0, 1.0  # at rest to within the regularisation: gh_ij ~ 0
    upsilon = upsilon_of_shape(gd_xx, gd_yy, gd_xy, gd_zz, norm2, table, n, cohesion_ratio, upsilon_max)
    scale = upsilon / sqrt(norm2 + gamma0 * gamma0)
    den = 1.0 - scale * gd_zz
    return ratio_k(1.0 - scale * gd_xx, den, k_min, k_max), ratio_k(1.0 - scale * gd_yy, den, k_min, k_max)


cdef inline (double, double, double) yield_criterion_tensor(double gd_xx, double gd_yy, double gd_xy,
                                                            const double* table, Py_ssize_t n, double gamma0,
                                                            double k_min, double k_max, double cohesion_ratio,
                                                            double upsilon_max) noexcept nogil:
    """(K_xx, K_yy, K_xy) of the yield-criterion law as a tensor, clipped on its principal values."""
    cdef double gd_zz = -(gd_xx + gd_yy)
    cdef double norm2 = 0.5 * (gd_xx * gd_xx + gd_yy * gd_yy + gd_zz * gd_zz + 2.0 * gd_xy * gd_xy)
    cdef double upsilon, scale, den, a, d, c, mean, radius, lo, hi, k_hi, k_lo, k_mean, k_slope
    if norm2 <= 1e-12 * gamma0 * gamma0:
        return 1.0, 1.0, 0.0  # at rest to within the regularisation
    upsilon = upsilon_of_shape(gd_xx, gd_yy, gd_xy, gd_zz, norm2, table, n, cohesion_ratio, upsilon_max)
    scale = upsilon / sqrt(norm2 + gamma0 * gamma0)
    den = 1.0 - scale * gd_zz
    if den <= 0.0:
        return k_max, k_max, 0.0
    a = 1.0 - scale * gd_xx  # the numerator tensor I - upsilon gh, in-plane
    d = 1.0 - scale * gd_yy
    c = -scale * gd_xy
    mean = 0.5 * (a + d)
    radius = sqrt(0.25 * (a - d) * (a - d) + c * c)
    lo = mean - radius
    hi = mean + radius
    if lo > 0.0 and lo >= k_min * den and hi <= k_max * den:  # no clipping
        return a / den, d / den, c / den
    k_hi = ratio_k(hi, den, k_min, k_max)
    k_lo = ratio_k(lo, den, k_min, k_max)
    k_mean = 0.5 * (k_hi + k_lo)
    if radius <= 0.0:
        return k_mean, k_mean, 0.0
    k_slope = (k_hi - k_lo) / (2.0 * radius)  # f(N) = k_mean I + k_slope (N - mean I) on the eigenvectors of N
    return k_mean + k_slope * (a - mean), k_mean + k_slope * (d - mean), k_slope * c


cdef inline (double, double) savage_hutter_k(double dudx, double dvdy, double cos2_phi,
                                             double tan_delta) noexcept nogil:
    """Savage-Hutter K_x, K_y for one cell (active where the flow extends, within ``SAVAGE_HUTTER_DEAD_BAND``)."""
    cdef double cos2_delta = 1.0 / (1.0 + tan_delta * tan_delta)
    cdef double root = sqrt(larger(1.0 - cos2_phi / cos2_delta, 0.0))
    cdef double kx, ky, root_y
    if dudx >= -SAVAGE_HUTTER_DEAD_BAND:
        kx = 2.0 / cos2_phi * (1.0 - root) - 1.0
    else:
        kx = 2.0 / cos2_phi * (1.0 + root) - 1.0
    root_y = sqrt((kx - 1.0) * (kx - 1.0) + 4.0 * tan_delta * tan_delta)
    if dvdy >= -SAVAGE_HUTTER_DEAD_BAND:
        ky = 0.5 * (kx + 1.0 - root_y)
    else:
        ky = 0.5 * (kx + 1.0 + root_y)
    return kx, ky
