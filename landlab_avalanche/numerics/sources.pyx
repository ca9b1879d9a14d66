# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Gravity, basal friction (with curvature) and entrainment over a time step, with the mass held fixed.

Compiled with Cython at install (``setup.py``); the rows of
``apply_sources_and_friction`` run in parallel on OpenMP threads where the
compiler supports OpenMP (``OMP_NUM_THREADS`` sets how many), each row
writing only its own cells, so the results do not depend on the number of
threads.
"""
from cython.parallel cimport prange
from libc.stdint cimport int8_t, int64_t

from ..physics._friction cimport basal_law, reduced_speed
from ._bed cimport Dams, barrier_reaction, bed_norm, bed_pull, dams_of

from .codes import B_X, B_Y, CORE, COS_BETA, MASS, MOMENTUM_X, MOMENTUM_Y, MOVING, REST

cdef int8_t _CORE = CORE, _MOVING = MOVING, _REST = REST
cdef Py_ssize_t _MASS = MASS, _MX = MOMENTUM_X, _MY = MOMENTUM_Y, _BX = B_X, _BY = B_Y, _COS = COS_BETA


cdef inline void _source_cell(double[:, :, ::1] U, const double[:, :, ::1] T, const double[:, :, ::1] C,
                              const int8_t[:, ::1] status, const int8_t[:, ::1] moving, int law,
                              const double[:, :, ::1] P, double g, double curvature, double thin_layer, double dt,
                              Py_ssize_t r, Py_ssize_t c, const Dams* dm) noexcept nogil:
    """Gravity and friction on one cell (``apply_sources_and_friction``)."""
    cdef Py_ssize_t k
    cdef double big_h, cos_b, h, pull, qx, qy, q, ux, uy, g_n, u_star, speed, c0, c2, f
    if status[r, c] != _CORE or (moving[r, c] != _MOVING and U[_MX, r, c] == 0.0 and U[_MY, r, c] == 0.0):
        return
    big_h = U[_MASS, r, c]
    cos_b = T[_COS, r, c]
    h = big_h * cos_b
    if big_h <= 0.0 or h < thin_layer:
        U[_MX, r, c] = 0.0
        U[_MY, r, c] = 0.0
        return
    pull = dt * bed_pull(big_h, g, cos_b)
    qx, qy = barrier_reaction(U[_MX, r, c] + pull * T[_BX, r, c], U[_MY, r, c] + pull * T[_BY, r, c], dm,
                              &status[0, 0], status.shape[1], r * status.shape[1] + c, T[_BX, r, c], T[_BY, r, c])
    q = bed_norm(qx, qy, T[_BX, r, c], T[_BY, r, c])
    ux = qx / big_h
    uy = qy / big_h
    g_n = g * cos_b
    if curvature > 0.0:  # C holds b_xx, b_xy, b_yy only with curvature on
        g_n += curvature * cos_b * (C[0, r, c] * ux * ux + 2.0 * C[1, r, c] * ux * uy + C[2, r, c] * uy * uy)
        if 0.0 > g_n:
            g_n = 0.0
    u_star = q / big_h
    speed = u_star
    for k in range(2):  # exact for laws with speed-independent c0, c2
        c0, c2 = basal_law(law, P, r, c, h, speed, g, g_n)
        speed = reduced_speed(u_star, c0, c2, dt)
    f = speed / u_star if u_star > 0.0 else 0.0
    U[_MX, r, c] = f * qx
    U[_MY, r, c] = f * qy


def apply_sources_and_friction(double[:, :, ::1] U, const double[:, :, ::1] T, const double[:, :, ::1] C,
                               const int8_t[:, ::1] status, const int8_t[:, ::1] moving, int law,
                               const double[:, :, ::1] P, double g, double curvature, double thin_layer, double dt,
                               int64_t[::1] box, int64_t[:, ::1] spans, int threads=1, *, tuple dams=None):
    """Gravity and basal friction over ``dt``, the mass held fixed, the rows shared among ``threads`` OpenMP threads.

    The momentum gains ``dt`` times the downslope pull of gravity; friction
    (the law with integer code ``law`` and coefficients ``P``, see
    :mod:`landlab_avalanche.physics.friction`) then shrinks its magnitude (bed
    metric) without ever reversing it, so a mass it can hold ends exactly at
    rest.  The bed-normal load is ``g cos(beta)``, plus ``curvature`` times the
    centrifugal ``kappa |u|^2 = cos(beta) b_ij u^i u^j`` (never below zero).
    Below the thin-layer thickness (m) the momentum stays zero.  A cell that
    ``classify_motion`` found held at rest and that has taken up no momentum
    since is left exactly at rest: gravity, the pressure and the walls on it
    are within what friction holds.  The closed barriers of ``dams``
    (``FlowSolver.dams``) take up the pull into them, as walls do.
    """
    cdef Dams dams_
    cdef const Dams* dm = dams_of(dams, &dams_)
    cdef Py_ssize_t r, c, r0 = box[0], r1 = box[1]  # (prange takes its bounds from plain variables)
    if threads < 1:
        threads = 1
    for r in prange(r0, r1, nogil=True, schedule="static", num_threads=threads):
        for c in range(spans[r, 0], spans[r, 1]):
            _source_cell(U, T, C, status, moving, law, P, g, curvature, thin_layer, dt, r, c, dm)


def entrain(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status, double[:, :] erodible,
            const double[:, :] coefficient, double thin_layer, double dt, int64_t[::1] box, int64_t[:, ::1] spans):
    """Take up erodible bed material at the rate k_e |u| (m/s of bed-normal thickness) over ``dt``.

    Never more than the erodible thickness there; the entrained mass joins
    the flow at rest, so the momentum Q is unchanged and the flow slows.
    Returns the entrained volume per unit horizontal cell area, summed (m).
    """
    cdef Py_ssize_t r, c
    cdef double total = 0.0, k, cos_b, speed, taken
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                k = coefficient[r, c]
                if status[r, c] != _CORE or k <= 0.0 or erodible[r, c] <= 0.0 or U[_MASS, r, c] <= 0.0:
                    continue
                cos_b = T[_COS, r, c]
                if U[_MASS, r, c] * cos_b < thin_layer:
                    continue
                speed = bed_norm(U[_MX, r, c], U[_MY, r, c], T[_BX, r, c], T[_BY, r, c]) / U[_MASS, r, c]
                taken = k * speed * dt
                if erodible[r, c] < taken:
                    taken = erodible[r, c]
                if taken <= 0.0:
                    continue
                erodible[r, c] -= taken
                U[_MASS, r, c] += taken / cos_b
                total += taken / cos_b
    return total


cdef inline void _stage_load_cell(const double[:, :, ::1] U, const double[:, :, ::1] T, const double[:, :, ::1] C,
                                  const int8_t[:, ::1] status, const int8_t[:, ::1] moving, int law,
                                  const double[:, :, ::1] P, double g, double curvature, double thin_layer,
                                  double dt, double[:, :, ::1] out, Py_ssize_t r, Py_ssize_t c) noexcept nogil:
    """Gravity's impulse and friction's bound of one cell over ``dt`` (``stage_loads``)."""
    cdef double big_h, cos_b, h, pull, ux, uy, g_n, speed, c0, c2
    out[0, r, c] = 0.0
    out[1, r, c] = 0.0
    out[2, r, c] = 0.0
    # a cell held at rest (REST) keeps exactly zero momentum; one next to a moving cell (PUSHED) may be pushed
    # off, and then gravity and friction act on it as on the moving ones
    if status[r, c] != _CORE or (moving[r, c] == _REST and U[_MX, r, c] == 0.0 and U[_MY, r, c] == 0.0):
        return
    big_h = U[_MASS, r, c]
    cos_b = T[_COS, r, c]
    h = big_h * cos_b
    if big_h <= 0.0 or h < thin_layer:
        return
    pull = dt * bed_pull(big_h, g, cos_b)
    out[0, r, c] = pull * T[_BX, r, c]
    out[1, r, c] = pull * T[_BY, r, c]
    ux = U[_MX, r, c] / big_h
    uy = U[_MY, r, c] / big_h
    g_n = g * cos_b
    if curvature > 0.0:
        g_n += curvature * cos_b * (C[0, r, c] * ux * ux + 2.0 * C[1, r, c] * ux * uy + C[2, r, c] * uy * uy)
        if 0.0 > g_n:
            g_n = 0.0
    speed = bed_norm(ux, uy, T[_BX, r, c], T[_BY, r, c])
    c0, c2 = basal_law(law, P, r, c, h, speed, g, g_n)
    out[2, r, c] = big_h * dt * (c0 + c2 * speed * speed)


def stage_loads(const double[:, :, ::1] U, const double[:, :, ::1] T, const double[:, :, ::1] C,
                const int8_t[:, ::1] status, const int8_t[:, ::1] moving, int law, const double[:, :, ::1] P,
                double g, double curvature, double thin_layer, double dt, int64_t[::1] box, int64_t[:, ::1] spans,
                double[:, :, ::1] out, int threads=1):
    """Gravity and friction of a stage of the implicit stress solve, from the stage's input state, into ``out``.

    ``out[0]``, ``out[1]``: the momentum (m2/s) gravity's downslope pull
    gives each cell over ``dt``, from its input mass; ``out[2]``: the
    momentum (m2/s) basal friction can take from it over ``dt`` (the law with code
    ``law`` and coefficients ``P`` at the input speed, the bed-normal load
    with ``curvature`` as in ``apply_sources_and_friction``).  Cells at rest
    that ``classify_motion`` held (REST), dry and thin cells get 0.  The solve
    (``plastic.plastic_solve``) adds the pull and takes friction as a bound
    on each cell's speed change together with the stress, so that a deposit
    held by its neighbours and walls stops exactly.
    """
    cdef Py_ssize_t r, c, r0 = box[0], r1 = box[1]
    if threads < 1:
        threads = 1
    for r in prange(r0, r1, nogil=True, schedule="static", num_threads=threads):
        for c in range(spans[r, 0], spans[r, 1]):
            _stage_load_cell(U, T, C, status, moving, law, P, g, curvature, thin_layer, dt, out, r, c)


def detrain(double[:, :, ::1] U, const double[:, :, ::1] T, const int8_t[:, ::1] status, double[:, :] deposit,
            const double[:, :] resistance, double rate, double max_speed, double max_thickness, double dt,
            double cell_area, int64_t[::1] box, int64_t[:, ::1] spans):
    """Forest detrainment over ``dt``: slow, thin flow leaves bed-normal thickness ``rate * c`` (m/s) behind.

    In every core cell of the region where the resistance coefficient c
    (``resistance``, -) is > 0, the flow moves (speed with the bed metric
    > 0: a mass at rest is deposit already and stays flow), no faster than
    ``max_speed`` (m/s) and no thicker than ``max_thickness`` (bed-normal,
    m), the bed-normal thickness ``min(h, dt * rate * c)`` leaves the flow:
    H = h / cos(beta) shrinks by it over cos(beta), the momentum by the same
    factor (the snow left behind takes its momentum: the velocity is
    unchanged, no energy is made), and ``deposit`` (bed-normal thickness,
    m) gains it.  Runs on one thread (a sum over the region, cheap beside
    the flux stages).  Returns the detrained volume (m3): what H lost,
    summed, times ``cell_area`` (m2).
    """
    cdef Py_ssize_t r, c
    cdef double total = 0.0, coefficient, big_h, cos_b, h, speed, left, new_h, f
    with nogil:
        for r in range(box[0], box[1]):
            for c in range(spans[r, 0], spans[r, 1]):
                coefficient = resistance[r, c]
                big_h = U[_MASS, r, c]
                if status[r, c] != _CORE or coefficient <= 0.0 or big_h <= 0.0:
                    continue
                cos_b = T[_COS, r, c]
                h = big_h * cos_b
                if h > max_thickness:
                    continue
                speed = bed_norm(U[_MX, r, c], U[_MY, r, c], T[_BX, r, c], T[_BY, r, c]) / big_h
                if speed <= 0.0 or speed > max_speed:
                    continue
                left = dt * rate * coefficient
                if left <= 0.0:
                    continue
                if left >= h:  # all of it: the cell empties exactly
                    new_h = 0.0
                    U[_MX, r, c] = 0.0
                    U[_MY, r, c] = 0.0
                else:
                    new_h = big_h - left / cos_b
                    f = new_h / big_h
                    U[_MX, r, c] = f * U[_MX, r, c]
                    U[_MY, r, c] = f * U[_MY, r, c]
                U[_MASS, r, c] = new_h
                deposit[r, c] += (big_h - new_h) * cos_b
                total += big_h - new_h
    return total * cell_area
