"""Basal friction laws and the rule that friction can stop the mass but never push it.

Every law gives the basal shear stress tau_b opposing the velocity; per unit
mass of a layer of bed-normal thickness h it is a deceleration, written
``a(|u|) = c0 + c2 |u|^2``, with c0 itself allowed to depend on ``|u|``.  ``g_n`` is the
bed-normal load per unit mass: ``g cos(beta)``, plus the centrifugal term
``kappa |u|^2`` when curvature is on.

Resistance areas (a forest) add a drag to any law, ``tau_res = 0.5 rho c |u|^2``
with the dimensionless ``resistance_coefficient`` c (``c2 += c / (2 h)``); on a
uniform slope the steady speed of Coulomb friction with drag is
``sqrt(2 g h (sin b - tan(delta) cos b) / c)`` (:func:`drag_steady_speed`).

``"coulomb"`` (Fei et al. 2016)::

    tau_b = tan(delta) rho g_n h                      c0 = tan(delta) g_n,  c2 = 0

``"voellmy"`` (Voellmy 1955, with an optional yield stress tau_0)::

    tau_b = mu rho g_n h + rho g |u|^2 / xi + tau_0   c0 = mu g_n + tau_0 / (rho h),
                                                      c2 = g / (xi h)

``"pouliquen_forterre"`` (Pouliquen & Forterre 2002): tau_b = mu(h, Fr) rho g_n h
with the Froude number ``Fr = |u| / sqrt(g_n h)`` and::

    mu = tan(delta_1) + (tan(delta_2) - tan(delta_1)) / (beta h / (L Fr) + 1)   for Fr >= beta
    mu = tan(delta_1) + (tan(delta_2) - tan(delta_1)) / (h / L + 1)             for Fr <  beta

(the second line, mu_stop(h), is the first at Fr = beta: a layer thinner than
h_stop(theta) = L (tan delta_2 - tan theta) / (tan theta - tan delta_1) does not
flow on a slope theta, and steady flows obey Fr = beta h / h_stop(theta)).

Friction is applied *after* the driving forces, implicitly, as a pure
reduction of speed along the direction of the provisional velocity u*: the new
speed x solves::

    x = max(|u*| - dt a(x), 0)

(a quadratic for given c0, c2; a speed-dependent c0 is iterated twice from
``x = |u*|``).  So a layer whose driving force is below friction stays exactly at
rest, a sliding mass comes to a true stop instead of oscillating about zero,
and steady flows have the exact steady speed of the law whatever the step.

The compiled kernels evaluate the laws through ``basal_law(code, P, r, c, h,
speed, g, g_n) -> (c0, c2)`` and the speed reduction through
``reduced_speed`` (``physics/_friction.pxd``, inlined into the Cython
kernels), reading the coefficients from the stack ``P[k, r, c]`` (one layer
per coefficient, so every coefficient can vary in space);
:data:`FRICTION_LAWS` lists the laws with their integer codes and
coefficients.
"""
from typing import NamedTuple

import numpy as np


def coulomb_friction_deceleration(basal_friction_angle, slope_angle, g=9.81):
    """Deceleration tan(delta) * g * cos(beta) of Coulomb friction.

    Parameters
    ----------
    basal_friction_angle : float or array_like
        delta (deg).
    slope_angle : float or array_like
        Bed inclination beta (deg).
    g : float, optional
        Gravitational acceleration (m/s2).

    Returns
    -------
    ndarray
        a_f (m/s2).

    Examples
    --------
    >>> from landlab_avalanche.physics import coulomb_friction_deceleration
    >>> round(float(coulomb_friction_deceleration(45.0, 0.0, g=10.0)), 6)
    10.0
    """
    return np.tan(np.radians(basal_friction_angle)) * g * np.cos(np.radians(slope_angle))


#: Integer code of each law, as the compiled kernels take it (``basal_law`` in ``physics/_friction.pxd``).
COULOMB, VOELLMY, POULIQUEN_FORTERRE = 0, 1, 2
#: Added to a law's code where resistance areas (forest) add their drag
#: ``tau_res = 0.5 rho c |u|^2`` (``c``: ``resistance_coefficient``, the last plane of the
#: coefficients P): per unit mass of a layer h thick, ``c2`` grows by ``c / (2 h)``.
DRAG = 8


class FrictionLaw(NamedTuple):
    """One basal friction law: its code in the compiled kernels and its coefficients.

    ``coefficients`` are ``(keyword, transform)``: the keyword of
    :class:`~landlab_avalanche.AvalancheFlow` that sets it (its units and
    range are in :mod:`landlab_avalanche.parameters`) and how the user's
    value becomes the stored coefficient (``"tan"`` for angles in deg,
    ``"per_density"`` for stresses, or None).
    """

    code: int
    coefficients: tuple


#: The one registry of the friction laws, by name.
FRICTION_LAWS = {
    "coulomb": FrictionLaw(COULOMB, (("basal_friction_angle", "tan"),)),
    "voellmy": FrictionLaw(VOELLMY, (("voellmy_mu", None), ("voellmy_xi", None), ("yield_stress", "per_density"))),
    "pouliquen_forterre": FrictionLaw(
        POULIQUEN_FORTERRE,
        (("pouliquen_delta1", "tan"), ("pouliquen_delta2", "tan"), ("pouliquen_beta", None),
         ("pouliquen_length", None)),
    ),
}


def drag_steady_speed(h, slope_angle, basal_friction_angle, resistance_coefficient, g=9.81):
    """Speed (m/s) of steady uniform Coulomb flow with the drag of a resistance area: g sin(b) = tan(d) g cos(b) + c u^2 / (2 h).

    Examples
    --------
    >>> from landlab_avalanche.physics.friction import drag_steady_speed
    >>> round(float(drag_steady_speed(1.0, 35.0, 25.0, 0.2)), 3)
    4.335
    """
    b, d = np.radians(slope_angle), np.radians(basal_friction_angle)
    return np.sqrt(2.0 * g * h * (np.sin(b) - np.tan(d) * np.cos(b)) / resistance_coefficient)


def voellmy_steady_speed(h, slope_angle, mu, xi, g=9.81):
    """Speed (m/s) of steady uniform Voellmy flow: g sin(b) h = mu g cos(b) h + g u^2 / xi.

    Examples
    --------
    >>> from landlab_avalanche.physics.friction import voellmy_steady_speed
    >>> round(float(voellmy_steady_speed(1.0, 30.0, 0.2, 500.0)), 3)
    12.783
    """
    b = np.radians(slope_angle)
    return np.sqrt(xi * h * (np.sin(b) - mu * np.cos(b)))


def pouliquen_h_stop(slope_angle, delta1, delta2, length):
    """h_stop (m) of the Pouliquen-Forterre law on a slope (deg), for delta1 < slope < delta2.

    Examples
    --------
    >>> from landlab_avalanche.physics.friction import pouliquen_h_stop
    >>> round(float(pouliquen_h_stop(25.0, 20.0, 30.0, 1.0)), 4)
    1.0851
    """
    t = np.tan(np.radians(slope_angle))
    t1, t2 = np.tan(np.radians(delta1)), np.tan(np.radians(delta2))
    return length * (t2 - t) / (t - t1)
