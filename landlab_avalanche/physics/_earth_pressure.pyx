# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Python entry points to the compiled earth-pressure laws of ``_earth_pressure.pxd``: one cell, or arrays of them.

``physics.earth_pressure`` exports them under their names there
(``yield_criterion_k``, ``yield_criterion_tensor``, ``savage_hutter_k``);
the kernels inline the laws themselves.
"""
#: Strain rates (1/s) smaller in magnitude than this count as zero (active state) in Savage-Hutter.
SH_DEAD_BAND = SAVAGE_HUTTER_DEAD_BAND


cdef inline const double* _start(const double[::1] table):
    return &table[0] if table is not None and table.shape[0] > 0 else NULL


def k_of_yield_criterion(double gd_xx, double gd_yy, double gd_xy, const double[::1] table, double gamma0,
                         double k_min, double k_max, double cohesion_ratio=0.0, double upsilon_max=1.0):
    """K_x, K_y of the yield-criterion law for one cell (strain rates in 1/s).

    ``table`` is upsilon on a uniform grid of the Lode angle
    (``yield_criteria.upsilon_table``), ``gamma0`` the regularisation (1/s),
    ``cohesion_ratio`` c cot(phi) / P (-) (see ``yield_criteria.cohesive_upsilon``).
    """
    return yield_criterion_k(gd_xx, gd_yy, gd_xy, _start(table), table.shape[0], gamma0, k_min, k_max,
                             cohesion_ratio, upsilon_max)


def k_tensor_of_yield_criterion(double gd_xx, double gd_yy, double gd_xy, const double[::1] table, double gamma0,
                                double k_min, double k_max, double cohesion_ratio=0.0, double upsilon_max=1.0):
    """The yield-criterion law as a tensor: (K_xx, K_yy, K_xy) in the frame of the strain rates (1/s).

    ``K_ij = (delta_ij - upsilon gh_ij) / (1 - upsilon gh_zz)`` in any
    orthonormal bed frame (x, y), shear included,
    ``K_xy = -upsilon gh_xy / (1 - upsilon gh_zz)``: the law is isotropic, so
    the tensor turns with the frame and its principal values do not depend
    on it.  The clipping to ``[k_min, k_max]`` acts on the principal values
    (a non-positive principal numerator gives k_min, a non-positive
    denominator k_max for both), so it is frame-indifferent too; without
    shear these are the clipped K_x, K_y of ``yield_criterion_k``.
    """
    return yield_criterion_tensor(gd_xx, gd_yy, gd_xy, _start(table), table.shape[0], gamma0, k_min, k_max,
                                  cohesion_ratio, upsilon_max)


def k_of_savage_hutter(double dudx, double dvdy, double cos2_phi, double tan_delta):
    """Savage-Hutter K_x, K_y for one cell (active where the flow extends), from cos^2(phi) and tan(delta)."""
    return savage_hutter_k(dudx, dvdy, cos2_phi, tan_delta)


def yield_k_many(const double[::1] gxx, const double[::1] gyy, const double[::1] gxy, const double[::1] table,
                 double gamma0, double k_min, double k_max, double ratio, double upsilon_max, double[::1] kx,
                 double[::1] ky):
    """``yield_criterion_k`` of each of the strain rates (gxx, gyy, gxy) into kx, ky."""
    cdef Py_ssize_t i, n = table.shape[0]
    cdef const double* t = _start(table)
    with nogil:
        for i in range(gxx.shape[0]):
            kx[i], ky[i] = yield_criterion_k(gxx[i], gyy[i], gxy[i], t, n, gamma0, k_min, k_max, ratio, upsilon_max)


def savage_hutter_k_many(const double[::1] dudx, const double[::1] dvdy, double cos2_phi,
                         const double[::1] tan_delta, double[::1] kx, double[::1] ky):
    """``savage_hutter_k`` of each cell (its strain rates and tan(delta)) into kx, ky."""
    cdef Py_ssize_t i
    with nogil:
        for i in range(dudx.shape[0]):
            kx[i], ky[i] = savage_hutter_k(dudx[i], dvdy[i], cos2_phi, tan_delta[i])
