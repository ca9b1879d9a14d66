"""Analytical reference solutions for testing granular-avalanche models.

This module collects closed-form (or quasi closed-form) solutions of the
depth-averaged Savage-Hutter / shallow-granular-flow equations on a planar
incline with Coulomb basal friction and a constant earth-pressure
coefficient ``K``. They are meant as verification benchmarks for the
numerical components of :mod:`landlab_avalanche`.

Conventions used throughout:

* ``x`` and ``y`` are lengths measured parallel to the bed (m); ``x`` points
  downslope, ``y`` across the slope.
* ``h`` is the flow thickness measured normal to the bed (m).
* ``u`` and ``v`` are the bed-parallel, depth-averaged velocities in the
  ``x`` and ``y`` directions (m/s).
* ``slope_angle`` (inclination of the bed, often called beta, theta or zeta)
  and ``friction_angle`` (basal friction angle delta, so that the Coulomb
  friction coefficient is ``tan(delta)``) are given in degrees (deg).
* ``g`` is the gravitational acceleration (m/s^2), 9.81 by default.
* ``K`` is a constant (isotropic) earth-pressure coefficient (-), 1 by
  default (hydrostatic pressure).

Solutions provided:

1. A rigid block sliding from rest on an incline
   (:func:`sliding_mass_acceleration`, :func:`sliding_mass_position`,
   :func:`sliding_mass_velocity`).
2. The dam-break on an inclined plane with Coulomb friction
   (:func:`dam_break`, :func:`dam_break_fronts`), after Mangeney et al.
   (2000) and Faccanoni & Mangeney (2013).
3. The exact spreading of a one-dimensional parabolic cap
   (:func:`parabolic_cap_1d`, :func:`parabolic_cap_1d_half_length`,
   :func:`parabolic_cap_1d_valid`).
4. The two-dimensional elliptic-paraboloid similarity solution of Hutter,
   Siegel, Savage & Nohguchi (1993) (:func:`similarity_solution`,
   :func:`similarity_scales`).
5. Energy-line (travel-angle) relations (:func:`travel_angle`,
   :func:`energy_line_stop_distance`).

All functions depend on numpy only; the ordinary differential equations of
the similarity solution are integrated with a fixed-step fourth-order
Runge-Kutta scheme implemented here.

References
----------
Faccanoni, G., Mangeney, A. (2013). Exact solution for granular flows.
International Journal for Numerical and Analytical Methods in Geomechanics,
37(10), 1408-1433.

Hutter, K., Siegel, M., Savage, S. B., Nohguchi, Y. (1993). Two-dimensional
spreading of a granular avalanche down an inclined plane. Part I: theory.
Acta Mechanica, 100, 37-68.

Mangeney, A., Heinrich, P., Roche, R. (2000). Analytical solution for
testing debris avalanche numerical models. Pure and Applied Geophysics,
157, 1081-1096.

Savage, S. B., Hutter, K. (1989). The motion of a finite mass of granular
material down a rough incline. Journal of Fluid Mechanics, 199, 177-215.
"""

import math

import numpy as np

from ._validation import real_array

__all__ = [
    "sliding_mass_acceleration",
    "sliding_mass_position",
    "sliding_mass_velocity",
    "dam_break_fronts",
    "dam_break",
    "parabolic_cap_1d_half_length",
    "parabolic_cap_1d",
    "parabolic_cap_1d_valid",
    "similarity_scales",
    "similarity_solution",
    "travel_angle",
    "energy_line_stop_distance",
]

# Fixed step (in nondimensional time) of the RK4 integration of the
# similarity-solution shape ODEs, and the nondimensional time at which the
# integration is started from the power series about tau = 0.
_SIMILARITY_DTAU = 1.0e-4
_SIMILARITY_TAU_START = 1.0e-2


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def _scalar_or_array(value):
    """Return a Python float for 0-d input, else a numpy array."""
    value = np.asarray(value, dtype=float)
    if value.ndim == 0:
        return float(value)
    return value


def _check_time(t):
    """Return ``t`` as a float array, raising if any time is negative."""
    t = real_array("t", t, "s")
    if np.any(t < 0.0):
        raise ValueError("time must be non-negative")
    return t


def _check_scalar_time(t):
    """Return ``t`` as a non-negative Python float."""
    t_arr = real_array("t", t, "s")
    if t_arr.ndim != 0:
        raise ValueError("time must be a scalar")
    t = float(t_arr)
    if t < 0.0:
        raise ValueError("time must be non-negative")
    return t


def _slope_friction_terms(slope_angle, friction_angle):
    """Return ``(sin(slope), cos(slope), tan(friction))``."""
    beta = math.radians(slope_angle)
    return math.sin(beta), math.cos(beta), math.tan(math.radians(friction_angle))


def _net_acceleration(slope_angle, friction_angle, g):
    """Downslope acceleration g (sin beta - tan delta cos beta) in m/s^2."""
    sin_b, cos_b, tan_d = _slope_friction_terms(slope_angle, friction_angle)
    return g * (sin_b - tan_d * cos_b)


# ---------------------------------------------------------------------------
# 1. sliding rigid mass
# ---------------------------------------------------------------------------
def sliding_mass_acceleration(slope_angle, friction_angle, g=9.81):
    """Acceleration of a rigid block sliding down an incline with Coulomb friction.

    ``a = g (sin(beta) - tan(delta) cos(beta))``, positive downslope. The
    value is returned as is; a negative value means that a block already
    moving downslope decelerates (and that a block at rest does not move).

    Parameters
    ----------
    slope_angle : float
        Slope inclination beta (deg).
    friction_angle : float
        Basal friction angle delta (deg); friction coefficient tan(delta).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    float
        Bed-parallel acceleration (m/s^2), positive downslope.

    Examples
    --------
    >>> from landlab_avalanche.analytic import sliding_mass_acceleration
    >>> round(sliding_mass_acceleration(35.0, 25.0), 4)
    1.8796
    >>> import math
    >>> round(sliding_mass_acceleration(30.0, math.degrees(math.atan(0.4))), 4)
    1.5067
    """
    return float(_net_acceleration(slope_angle, friction_angle, g))


def sliding_mass_position(t, slope_angle, friction_angle, g=9.81):
    """Distance travelled along the bed by a block released from rest.

    ``s(t) = a t^2 / 2`` with ``a`` from :func:`sliding_mass_acceleration`.
    If ``a <= 0`` (friction angle at least the slope angle) static friction
    holds the block and ``s = 0``.

    Parameters
    ----------
    t : float or array_like
        Time since release (s), non-negative.
    slope_angle : float
        Slope inclination beta (deg).
    friction_angle : float
        Basal friction angle delta (deg).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    float or ndarray
        Bed-parallel downslope displacement (m).

    Examples
    --------
    >>> from landlab_avalanche.analytic import sliding_mass_position
    >>> round(sliding_mass_position(2.0, 35.0, 25.0), 3)
    3.759
    >>> sliding_mass_position(2.0, 20.0, 30.0)
    0.0
    """
    t = _check_time(t)
    a = max(sliding_mass_acceleration(slope_angle, friction_angle, g=g), 0.0)
    return _scalar_or_array(0.5 * a * t**2)


def sliding_mass_velocity(t, slope_angle, friction_angle, g=9.81):
    """Speed of a block released from rest on a frictional incline.

    ``v(t) = a t`` with ``a`` from :func:`sliding_mass_acceleration`; zero
    if ``a <= 0`` (the block stays at rest).

    Parameters
    ----------
    t : float or array_like
        Time since release (s), non-negative.
    slope_angle : float
        Slope inclination beta (deg).
    friction_angle : float
        Basal friction angle delta (deg).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    float or ndarray
        Bed-parallel downslope velocity (m/s).

    Examples
    --------
    >>> from landlab_avalanche.analytic import sliding_mass_velocity
    >>> round(sliding_mass_velocity(2.0, 35.0, 25.0), 4)
    3.7592
    """
    t = _check_time(t)
    a = max(sliding_mass_acceleration(slope_angle, friction_angle, g=g), 0.0)
    return _scalar_or_array(a * t)


# ---------------------------------------------------------------------------
# 2. dam break on an incline
# ---------------------------------------------------------------------------
def dam_break_fronts(t, h0, slope_angle, friction_angle, K=1.0, g=9.81):
    """Characteristic quantities and front positions of the inclined dam break.

    For the dam-break problem of :func:`dam_break`::

        m   = g sin(theta) - g cos(theta) tan(delta)
        c0  = sqrt(K g h0 cos(theta))
        x_A = m t^2 / 2 - c0 t        (upstream edge of the rarefaction)
        x_B = m t^2 / 2 + 2 c0 t      (downstream front, h = 0)

    Parameters
    ----------
    t : float or array_like
        Time since the dam is removed (s), non-negative.
    h0 : float
        Bed-normal thickness of the initial reservoir (m).
    slope_angle : float
        Slope inclination theta (deg).
    friction_angle : float
        Basal friction angle delta (deg).
    K : float, optional
        Earth-pressure coefficient (-).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    m : float
        Net downslope acceleration (m/s^2).
    c0 : float
        Initial gravity-wave speed in the reservoir (m/s).
    x_A : float or ndarray
        Bed-parallel position of the rear of the rarefaction wave (m).
    x_B : float or ndarray
        Bed-parallel position of the flow front (m).

    Examples
    --------
    >>> from landlab_avalanche.analytic import dam_break_fronts
    >>> m, c0, x_a, x_b = dam_break_fronts(10.0, 20.0, 30.0, 20.0)
    >>> [round(v, 3) for v in (m, c0, x_a, x_b)]
    [1.813, 13.035, -39.71, 351.343]
    """
    t = _check_time(t)
    sin_t, cos_t, tan_d = _slope_friction_terms(slope_angle, friction_angle)
    m = g * (sin_t - cos_t * tan_d)
    c0 = math.sqrt(K * g * h0 * cos_t)
    x_a = 0.5 * m * t**2 - c0 * t
    x_b = 0.5 * m * t**2 + 2.0 * c0 * t
    return float(m), float(c0), _scalar_or_array(x_a), _scalar_or_array(x_b)


def dam_break(x, t, h0, slope_angle, friction_angle, K=1.0, g=9.81):
    """Thickness and velocity of a dam break on an inclined plane with friction.

    Exact solution (Mangeney et al., 2000; Faccanoni & Mangeney, 2013) of
    the one-dimensional depth-averaged equations::

        h_t + (h u)_x = 0
        u_t + u u_x + K g cos(theta) h_x = g sin(theta) - g cos(theta) tan(delta)

    for an infinitely long reservoir of thickness ``h0`` occupying ``x < 0``
    and at rest at ``t = 0``, with a dry bed for ``x >= 0``. With ``m``,
    ``c0``, ``x_A`` and ``x_B`` from :func:`dam_break_fronts`::

        x <= x_A        : h = h0,                                 u = m t
        x_A < x <= x_B  : h = (2 c0 - x/t + m t/2)^2 / (9 K g cos(theta)),
                          u = 2/3 (x/t + c0 + m t)
        x > x_B         : h = 0,                                  u = 0

    At ``t = 0`` the initial state is returned (``h = h0`` for ``x < 0``, else
    0; ``u = 0``). The friction term assumes downslope motion, so the
    solution is physically meaningful for ``tan(delta) <= tan(theta)``
    (``m >= 0``); for ``m < 0`` the formula is still evaluated but describes
    friction pushing the reservoir upslope.

    Parameters
    ----------
    x : float or array_like
        Bed-parallel downslope coordinate, dam at ``x = 0`` (m).
    t : float
        Time since the dam is removed (s), non-negative.
    h0 : float
        Bed-normal thickness of the reservoir (m).
    slope_angle : float
        Slope inclination theta (deg).
    friction_angle : float
        Basal friction angle delta (deg).
    K : float, optional
        Earth-pressure coefficient (-).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    h : ndarray
        Bed-normal flow thickness (m), same shape as ``x``.
    u : ndarray
        Depth-averaged bed-parallel velocity (m/s), zero where ``h = 0``
        beyond the front.

    Examples
    --------
    >>> from landlab_avalanche.analytic import dam_break
    >>> h, u = dam_break([-100.0, 0.0, 100.0, 400.0], 10.0, 20.0, 30.0, 20.0)
    >>> [round(float(v), 3) for v in h]
    [20.0, 16.144, 8.262, 0.0]
    >>> [round(float(v), 3) for v in u]
    [18.128, 20.776, 27.442, 0.0]
    """
    t = _check_scalar_time(t)
    x = real_array("x", x, "m")
    h = np.zeros_like(x)
    u = np.zeros_like(x)
    if t == 0.0:
        h[x < 0.0] = h0
        return h, u

    m, c0, x_a, x_b = dam_break_fronts(t, h0, slope_angle, friction_angle, K=K, g=g)
    cos_t = math.cos(math.radians(slope_angle))

    reservoir = x <= x_a
    h[reservoir] = h0
    u[reservoir] = m * t

    fan = (x > x_a) & (x <= x_b)
    xi = x[fan] / t
    h[fan] = (2.0 * c0 - xi + 0.5 * m * t) ** 2 / (9.0 * K * g * cos_t)
    u[fan] = 2.0 / 3.0 * (xi + c0 + m * t)
    return h, u


# ---------------------------------------------------------------------------
# 3. one-dimensional parabolic cap
# ---------------------------------------------------------------------------
def _cap_constant(a0, h0, slope_angle, K, g):
    """Return ``c = 3/2 K g cos(zeta) V1`` (m^3/s^2) with ``V1 = 4/3 h0 a0``."""
    volume = 4.0 / 3.0 * h0 * a0
    return 1.5 * K * g * math.cos(math.radians(slope_angle)) * volume


def _cap_stretch_parameter(t, a0, c):
    """Solve ``sinh(2s)/2 + s = t sqrt(2c) / a0^(3/2)`` for ``s >= 0``.

    With ``R = a/a0 = cosh(s)^2`` this is the closed-form relation
    ``t(R) = a0^(3/2)/sqrt(2c) [sqrt(R(R-1)) + ln(sqrt(R) + sqrt(R-1))]``.
    The left-hand side is increasing and convex in ``s``, so Newton's method
    started from an upper bound of the root converges monotonically.
    """
    t = np.asarray(t, dtype=float)
    target = t * math.sqrt(2.0 * c) / a0**1.5
    # Both bounds exceed the root because sinh(2s)/2 >= s for s >= 0.
    s = np.minimum(0.5 * target, 0.5 * np.arcsinh(2.0 * target))
    for _ in range(100):
        f = 0.5 * np.sinh(2.0 * s) + s - target
        step = f / (np.cosh(2.0 * s) + 1.0)
        s = np.maximum(s - step, 0.0)
        if np.all(np.abs(step) <= 1.0e-15 * np.maximum(s, 1.0e-300)):
            break
    return s


def parabolic_cap_1d_half_length(t, a0, h0, slope_angle, K=1.0, g=9.81):
    """Half-length of a spreading one-dimensional parabolic cap.

    A cap ``h = h0(t) (1 - xi^2/a^2)`` of constant volume per unit width
    ``V1 = 4/3 h0 a`` spreads according to ``a'' = c / a^2`` with
    ``c = 3/2 K g cos(zeta) V1``, ``a(0) = a0`` and ``a'(0) = 0``, whose
    implicit solution is::

        t(R) = a0^(3/2) / sqrt(2 c) [sqrt(R (R - 1)) + ln(sqrt(R) + sqrt(R - 1))]

    with ``R = a / a0``. This is inverted to machine precision by Newton's
    method on ``R = cosh(s)^2``. The half-length does not depend on the
    friction angle.

    Parameters
    ----------
    t : float or array_like
        Time since release (s), non-negative.
    a0 : float
        Initial half-length of the cap, measured along the bed (m).
    h0 : float
        Initial maximum bed-normal thickness (m).
    slope_angle : float
        Slope inclination zeta (deg).
    K : float, optional
        Earth-pressure coefficient (-).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    float or ndarray
        Half-length ``a(t)`` (m).

    Examples
    --------
    >>> from landlab_avalanche.analytic import parabolic_cap_1d_half_length
    >>> a = parabolic_cap_1d_half_length([0.0, 1.0, 2.0, 5.0], 80.0, 4.0, 35.0)
    >>> [round(float(v), 5) for v in a]
    [80.0, 80.40112, 81.59657, 89.65909]
    """
    t = _check_time(t)
    c = _cap_constant(a0, h0, slope_angle, K, g)
    s = _cap_stretch_parameter(t, a0, c)
    return _scalar_or_array(a0 * np.cosh(s) ** 2)


def parabolic_cap_1d(
    x, t, a0, h0, slope_angle, friction_angle, x_c0=0.0, K=1.0, g=9.81
):
    """Thickness and velocity of a one-dimensional parabolic cap on an incline.

    Exact solution of the one-dimensional Savage-Hutter equations with a
    constant earth-pressure coefficient::

        h = h0(t) (1 - xi^2 / a^2)_+,   xi = x - x_c(t),   h0(t) = 3 V1 / (4 a)
        u = u_c(t) + xi a'(t) / a(t)

    where ``x_c = x_c0 + g (sin(zeta) - tan(delta) cos(zeta)) t^2 / 2`` and
    ``u_c = x_c'`` describe the centre released from rest, ``a(t)`` is given
    by :func:`parabolic_cap_1d_half_length` and
    ``a' = sqrt(2 c (1/a0 - 1/a))`` follows from the energy integral of
    ``a'' = c / a^2``. The Coulomb friction term is only correct where the
    material moves downslope; see :func:`parabolic_cap_1d_valid`.

    Parameters
    ----------
    x : float or array_like
        Bed-parallel downslope coordinate (m).
    t : float
        Time since release (s), non-negative.
    a0 : float
        Initial half-length of the cap (m).
    h0 : float
        Initial maximum bed-normal thickness (m).
    slope_angle : float
        Slope inclination zeta (deg).
    friction_angle : float
        Basal friction angle delta (deg).
    x_c0 : float, optional
        Initial position of the cap centre (m).
    K : float, optional
        Earth-pressure coefficient (-).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    h : ndarray
        Bed-normal thickness (m), same shape as ``x``.
    u : ndarray
        Depth-averaged downslope velocity (m/s); set to zero outside the
        cap where ``h = 0``.

    Examples
    --------
    >>> from landlab_avalanche.analytic import parabolic_cap_1d
    >>> h, u = parabolic_cap_1d([0.0, 40.0, 100.0], 5.0, 80.0, 4.0, 35.0, 25.0)
    >>> [round(float(v), 4) for v in h]
    [3.324, 3.4481, 0.9704]
    >>> [round(float(v), 4) for v in u]
    [8.4227, 10.0831, 12.5737]
    """
    t = _check_scalar_time(t)
    x = real_array("x", x, "m")
    c = _cap_constant(a0, h0, slope_angle, K, g)
    s = float(_cap_stretch_parameter(t, a0, c))
    a = a0 * math.cosh(s) ** 2
    # a' = sqrt(2c (1/a0 - 1/a)) = sqrt(2c/a0) tanh(s), since 1 - 1/R = tanh^2
    a_dot = math.sqrt(2.0 * c / a0) * math.tanh(s)
    acc = _net_acceleration(slope_angle, friction_angle, g)
    x_c = x_c0 + 0.5 * acc * t**2
    u_c = acc * t
    xi = x - x_c
    height = h0 * a0 / a
    h = np.maximum(height * (1.0 - (xi / a) ** 2), 0.0)
    u = np.where(h > 0.0, u_c + xi * a_dot / a, 0.0)
    return h, u


def parabolic_cap_1d_valid(a0, h0, slope_angle, friction_angle, K=1.0):
    """Check that the parabolic-cap solution moves downslope everywhere.

    The solution uses the Coulomb friction force for downslope motion, so it
    is only a solution of the Savage-Hutter equations while ``u >= 0`` over
    the whole cap. The slowest point is the rear margin, where
    ``u = u_c - a'``. Since ``a'' = c/a^2`` decreases with time,
    ``a' <= a''(0) t = 2 K g cos(zeta) h0 / a0 t`` while
    ``u_c = g cos(zeta) (tan(zeta) - tan(delta)) t``. Hence the velocity is
    downslope everywhere for all times if::

        tan(zeta) - tan(delta) >= 2 K h0 / a0

    and the condition is also necessary (the rear margin would move upslope
    just after release otherwise).

    Parameters
    ----------
    a0 : float
        Initial half-length of the cap (m).
    h0 : float
        Initial maximum bed-normal thickness (m).
    slope_angle : float
        Slope inclination zeta (deg).
    friction_angle : float
        Basal friction angle delta (deg).
    K : float, optional
        Earth-pressure coefficient (-).

    Returns
    -------
    bool
        True if the velocity is downslope everywhere at all times.

    Examples
    --------
    >>> from landlab_avalanche.analytic import parabolic_cap_1d_valid
    >>> parabolic_cap_1d_valid(80.0, 4.0, 35.0, 25.0)
    True
    >>> parabolic_cap_1d_valid(80.0, 4.0, 35.0, 33.0)
    False
    """
    margin = math.tan(math.radians(slope_angle)) - math.tan(
        math.radians(friction_angle)
    )
    return bool(margin >= 2.0 * K * h0 / a0)


# ---------------------------------------------------------------------------
# 4. two-dimensional similarity solution (Hutter et al., 1993)
# ---------------------------------------------------------------------------
def _similarity_coefficients(L_x, L_y, H, slope_angle, friction_angle, K_x, K_y):
    """Return the nondimensional coefficients ``(A, B, C, D)``."""
    sin_z, cos_z, tan_d = _slope_friction_terms(slope_angle, friction_angle)
    eps_x = H / L_x
    eps_y = H / L_y
    A = sin_z
    C = cos_z * tan_d
    B = eps_x * cos_z * K_x
    D = eps_y**2 / eps_x * cos_z * K_y
    if not A > C:
        raise ValueError(
            "the similarity solution needs a downslope-accelerating centre "
            "(friction_angle < slope_angle)"
        )
    return A, B, C, D


def _similarity_shape(
    tau, A, B, C, D, dtau=_SIMILARITY_DTAU, tau_start=_SIMILARITY_TAU_START
):
    """Integrate the shape ODEs of the similarity solution.

    Solves, with primes denoting d/dtau::

        G'' = 2 B / (G^2 F)
        F'' = 2 D / (G F^2) - C F' / ((A - C) tau)

    with ``G(0) = F(0) = 1`` and ``G'(0) = F'(0) = 0``. The ``1/tau`` term is
    singular at ``tau = 0``, so for ``tau <= tau_start`` the power series::

        G = 1 + B tau^2 + Q tau^4,   Q = -B (2 B + E) / 6
        F = 1 + E tau^2 + P tau^4,   E = D (A - C) / A,
                                     P = -D (B + 2 E) / (2 (3 + k)),  k = C / (A - C)

    is used, and it also provides the starting values of a fixed-step RK4
    integration (step at most ``dtau``) beyond ``tau_start``.

    Returns
    -------
    tuple of ndarray
        ``G, dG/dtau, F, dF/dtau`` at ``tau`` (same shape as ``tau``).
    """
    tau = np.asarray(tau, dtype=float)
    k = C / (A - C)
    E = D / (1.0 + k)
    P = -D * (B + 2.0 * E) / (2.0 * (3.0 + k))
    Q = -B * (2.0 * B + E) / 6.0

    def series(s):
        return (
            1.0 + B * s**2 + Q * s**4,
            2.0 * B * s + 4.0 * Q * s**3,
            1.0 + E * s**2 + P * s**4,
            2.0 * E * s + 4.0 * P * s**3,
        )

    def rhs(s, state):
        G, Gp, F, Fp = state
        return (Gp, 2.0 * B / (G * G * F), Fp, 2.0 * D / (G * F * F) - k * Fp / s)

    def rk4(s, state, step):
        k1 = rhs(s, state)
        y2 = tuple(y + 0.5 * step * d for y, d in zip(state, k1))
        k2 = rhs(s + 0.5 * step, y2)
        y3 = tuple(y + 0.5 * step * d for y, d in zip(state, k2))
        k3 = rhs(s + 0.5 * step, y3)
        y4 = tuple(y + step * d for y, d in zip(state, k3))
        k4 = rhs(s + step, y4)
        return tuple(
            y + step / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
            for y, d1, d2, d3, d4 in zip(state, k1, k2, k3, k4)
        )

    out = np.empty((4,) + tau.shape)
    flat_tau = tau.ravel()
    flat_out = out.reshape(4, -1)

    early = flat_tau <= tau_start
    for i, value in enumerate(series(flat_tau[early])):
        flat_out[i, early] = value

    later = np.flatnonzero(~early)
    if later.size:
        order = later[np.argsort(flat_tau[later], kind="stable")]
        s = tau_start
        state = tuple(float(v) for v in series(tau_start))
        for index in order:
            target = float(flat_tau[index])
            n_steps = int(math.ceil((target - s) / dtau - 1.0e-9))
            if n_steps > 0:
                step = (target - s) / n_steps
                for j in range(n_steps):
                    state = rk4(s + j * step, state, step)
                s = target
            flat_out[:, index] = state
    return out[0], out[1], out[2], out[3]


def similarity_scales(
    t, L_x, L_y, H, slope_angle, friction_angle, K_x=1.0, K_y=1.0, g=9.81
):
    """Shape functions and scales of the Hutter et al. (1993) similarity solution.

    The initial mass is the elliptic paraboloid
    ``h = H (1 - (x/L_x)^2 - (y/L_y)^2)`` at rest, centred at the origin. It
    keeps this shape with semi-axes ``L_x g_(tau)`` (downslope) and
    ``L_y f(tau)`` (across slope), where ``tau = t / sqrt(L_x / g)`` and::

        A = sin(zeta),            C = cos(zeta) tan(delta)
        B = eps_x cos(zeta) K_x,  D = eps_y^2 / eps_x cos(zeta) K_y
        eps_x = H / L_x,          eps_y = H / L_y
        g_'' = 2 B / (g_^2 f)
        f''  = 2 D / (g_ f^2) - C f' / ((A - C) tau)
        g_(0) = f(0) = 1,  g_'(0) = f'(0) = 0

    (primes are d/dtau). The equations are integrated with a fixed-step RK4
    scheme (step 1e-4) started at ``tau = 0.01`` from the fourth-order power
    series about ``tau = 0``, which is also used for smaller ``tau``. The
    centre moves as ``L_x (A - C) tau^2 / 2`` and the maximum thickness is
    ``H / (f g_)``.

    Parameters
    ----------
    t : float or array_like
        Time since release (s), non-negative.
    L_x : float
        Initial downslope semi-axis (m).
    L_y : float
        Initial cross-slope semi-axis (m).
    H : float
        Initial maximum bed-normal thickness (m).
    slope_angle : float
        Slope inclination zeta (deg).
    friction_angle : float
        Basal friction angle delta (deg); must be smaller than
        ``slope_angle``.
    K_x, K_y : float, optional
        Earth-pressure coefficients in the downslope and cross-slope
        directions (-).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    dict
        With float values for scalar ``t`` (arrays otherwise):

        ``"tau"``
            Nondimensional time (-).
        ``"g_"``, ``"f"``
            Downslope and cross-slope stretching factors (-).
        ``"dg_dtau"``, ``"df_dtau"``
            Their derivatives with respect to ``tau`` (-).
        ``"a"``, ``"b"``
            Current semi-axes ``L_x g_`` and ``L_y f`` (m).
        ``"centre"``
            Downslope (bed-parallel) position of the centre (m).
        ``"centre_velocity"``
            Downslope velocity of the centre (m/s).
        ``"h_max"``
            Maximum bed-normal thickness ``H / (f g_)`` (m).

    Examples
    --------
    >>> from landlab_avalanche.analytic import similarity_scales
    >>> sc = similarity_scales(5.0, 80.0, 80.0, 4.0, 35.0, 25.0)
    >>> [round(sc[k], 5) for k in ("g_", "f")]
    [1.11998, 1.03954]
    >>> round(sc["centre"], 3), round(sc["h_max"], 4)
    (23.495, 3.4356)
    """
    t = _check_time(t)
    A, B, C, D = _similarity_coefficients(
        L_x, L_y, H, slope_angle, friction_angle, K_x, K_y
    )
    time_unit = math.sqrt(L_x / g)
    tau = t / time_unit
    G, dG, F, dF = _similarity_shape(tau, A, B, C, D)
    result = {
        "tau": tau,
        "g_": G,
        "f": F,
        "dg_dtau": dG,
        "df_dtau": dF,
        "a": L_x * G,
        "b": L_y * F,
        "centre": 0.5 * L_x * (A - C) * tau**2,
        "centre_velocity": math.sqrt(g * L_x) * (A - C) * tau,
        "h_max": H / (F * G),
    }
    return {key: _scalar_or_array(value) for key, value in result.items()}


def similarity_solution(
    x, y, t, L_x, L_y, H, slope_angle, friction_angle, K_x=1.0, K_y=1.0, g=9.81
):
    """Thickness and velocity of the Hutter et al. (1993) similarity solution.

    With ``tau``, ``g_``, ``f`` and their tau-derivatives from
    :func:`similarity_scales`, ``xi = x / L_x - (A - C) tau^2 / 2`` and
    ``eta = y / L_y``::

        h = H / (f g_) [1 - (xi / g_)^2 - (eta / f)^2]_+
        u = sqrt(g L_x) [(A - C) tau + xi g_' / g_]
        v = sqrt(g L_x) (y / L_x) f' / f = (y / T) f' / f

    where ``T = sqrt(L_x / g)`` is the time unit. Note that ``v`` carries
    ``sqrt(g / L_x)`` (not ``sqrt(g / L_y)``) because time is scaled with
    ``L_x``; the two coincide for ``L_x = L_y``. The velocities are set to
    zero outside the mass (``h = 0``).

    The friction term uses the approximation ``v / |u| ~ v / u_c`` of the
    original paper (downslope velocity dominant), so the solution describes
    a mass that moves downslope everywhere.

    Parameters
    ----------
    x : float or array_like
        Bed-parallel downslope coordinate, origin at the initial centre (m).
    y : float or array_like
        Bed-parallel cross-slope coordinate, origin at the initial centre
        (m); broadcast against ``x``.
    t : float
        Time since release (s), non-negative.
    L_x : float
        Initial downslope semi-axis (m).
    L_y : float
        Initial cross-slope semi-axis (m).
    H : float
        Initial maximum bed-normal thickness (m).
    slope_angle : float
        Slope inclination zeta (deg).
    friction_angle : float
        Basal friction angle delta (deg); must be smaller than
        ``slope_angle``.
    K_x, K_y : float, optional
        Earth-pressure coefficients (-).
    g : float, optional
        Gravitational acceleration (m/s^2).

    Returns
    -------
    h : ndarray
        Bed-normal thickness (m).
    u : ndarray
        Downslope depth-averaged velocity (m/s).
    v : ndarray
        Cross-slope depth-averaged velocity (m/s).

    Examples
    --------
    >>> from landlab_avalanche.analytic import similarity_solution
    >>> h, u, v = similarity_solution(
    ...     [23.495, 60.0], [0.0, 20.0], 5.0, 80.0, 80.0, 4.0, 35.0, 25.0
    ... )
    >>> [round(float(val), 4) for val in h]
    [3.4356, 2.6666]
    >>> [round(float(val), 4) for val in u]
    [9.398, 10.8959]
    >>> [round(float(val), 4) for val in v]
    [0.0, 0.2874]
    """
    t = _check_scalar_time(t)
    x, y = np.broadcast_arrays(real_array("x", x, "m"), real_array("y", y, "m"))
    sc = similarity_scales(
        t, L_x, L_y, H, slope_angle, friction_angle, K_x=K_x, K_y=K_y, g=g
    )
    A, _, C, _ = _similarity_coefficients(
        L_x, L_y, H, slope_angle, friction_angle, K_x, K_y
    )
    tau, G, F = sc["tau"], sc["g_"], sc["f"]
    xi = x / L_x - 0.5 * (A - C) * tau**2
    eta = y / L_y
    h = np.maximum(sc["h_max"] * (1.0 - (xi / G) ** 2 - (eta / F) ** 2), 0.0)
    inside = h > 0.0
    u_scale = math.sqrt(g * L_x)
    u = np.where(inside, u_scale * ((A - C) * tau + xi * sc["dg_dtau"] / G), 0.0)
    v = np.where(inside, u_scale * (y / L_x) * sc["df_dtau"] / F, 0.0)
    return h, u, v


# ---------------------------------------------------------------------------
# 5. energy line
# ---------------------------------------------------------------------------
def travel_angle(z0, z1, horizontal_distance):
    """Travel (energy-line, Fahrboeschung) angle between two points.

    ``alpha = atan((z0 - z1) / horizontal_distance)``.

    Parameters
    ----------
    z0 : float or array_like
        Elevation of the starting point (m).
    z1 : float or array_like
        Elevation of the end (stopping) point (m).
    horizontal_distance : float or array_like
        Horizontal (map-plane) distance between the two points (m),
        positive.

    Returns
    -------
    float or ndarray
        Travel angle (deg).

    Examples
    --------
    >>> from landlab_avalanche.analytic import travel_angle
    >>> round(travel_angle(1000.0, 0.0, 1000.0), 4)
    45.0
    >>> round(travel_angle(500.0, 100.0, 1200.0), 4)
    18.4349
    """
    distance = real_array("horizontal_distance", horizontal_distance, "m")
    if np.any(distance <= 0.0):
        raise ValueError("horizontal_distance must be positive")
    drop = real_array("z0", z0, "m") - real_array("z1", z1, "m")
    return _scalar_or_array(np.degrees(np.arctan(drop / distance)))


def energy_line_stop_distance(drop_height, friction_angle):
    """Horizontal run-out of a Coulomb sliding mass from the energy line.

    A point mass released from rest loses, per unit mass, ``g tan(delta)``
    of energy per unit *horizontal* distance travelled (Coulomb friction on
    a bed of any inclination, no earth pressure, no curvature or centrifugal
    load and no energy loss at slope breaks). It therefore stops where the
    energy line of slope ``tan(delta)`` meets the ground, i.e. after a total
    horizontal distance (measured from the release point, including the
    sloping part of the path) of::

        drop_height / tan(delta)

    when it comes to rest on flat ground ``drop_height`` below the start.
    The travel angle of the deposit is then equal to ``friction_angle``.

    Parameters
    ----------
    drop_height : float or array_like
        Vertical drop between the release point and the flat run-out (m).
    friction_angle : float or array_like
        Basal friction angle delta (deg), in (0, 90).

    Returns
    -------
    float or ndarray
        Horizontal distance from release to stop (m).

    Examples
    --------
    >>> from landlab_avalanche.analytic import energy_line_stop_distance
    >>> round(energy_line_stop_distance(100.0, 45.0), 4)
    100.0
    >>> round(energy_line_stop_distance(300.0, 20.0), 3)
    824.243
    """
    delta = real_array("friction_angle", friction_angle, "deg")
    if np.any((delta <= 0.0) | (delta >= 90.0)):
        raise ValueError("friction_angle must be between 0 and 90 deg")
    drop = real_array("drop_height", drop_height, "m")
    return _scalar_or_array(drop / np.tan(np.radians(delta)))
