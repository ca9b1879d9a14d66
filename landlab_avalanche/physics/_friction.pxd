# The basal friction laws of physics.friction for the compiled (Cython) kernels: the same arithmetic, inlined.
cimport cython
from libc.math cimport sqrt


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline double reduced_speed(double speed, double c0, double c2, double dt) noexcept nogil:
    """The speed x >= 0 with x = speed - dt (c0 + c2 x^2), or 0 if friction can stop the mass."""
    cdef double reduced = speed - dt * c0
    if reduced <= 0.0:
        return 0.0
    return 2.0 * reduced / (1.0 + sqrt(1.0 + 4.0 * dt * c2 * reduced))


@cython.boundscheck(False)
@cython.wraparound(False)
cdef inline (double, double) basal_law(int code, const double[:, :, ::1] P, Py_ssize_t r, Py_ssize_t c, double h,
                                       double speed, double g, double g_n) noexcept nogil:
    """(c0, c2) of the law with this code (physics.friction.FRICTION_LAWS: 0 Coulomb, 1 Voellmy, 2 P-F) at (r, c).

    A code with ``DRAG`` (8) added is the law plus the drag of resistance areas, whose coefficient is P's last plane.
    """
    cdef double t1, t2, beta, length, froude, mu, drag = 0.0
    if code >= 8:
        drag = 0.5 * P[P.shape[0] - 1, r, c] / h
        code = code - 8
    if code == 0:
        return P[0, r, c] * g_n, drag
    if code == 1:
        return P[0, r, c] * g_n + P[2, r, c] / h, g / (P[1, r, c] * h) + drag
    t1 = P[0, r, c]
    t2 = P[1, r, c]
    beta = P[2, r, c]
    length = P[3, r, c]
    froude = speed / sqrt(g_n * h) if g_n > 0.0 else 0.0
    if froude >= beta:
        mu = t1 + (t2 - t1) / (beta * h / (length * froude) + 1.0)
    else:
        mu = t1 + (t2 - t1) / (h / length + 1.0)
    return mu * g_n, drag
