"""Basal friction laws and the rule that friction can stop the mass but never push it.

Coulomb friction (Fei et al. 2016): the basal shear stress is
``tau_b = tan(delta) * rho * g_z * h`` with ``g_z = g cos(beta)``, opposing the
velocity; per unit mass it is the deceleration ``a_f = tan(delta) * g_z``.

Friction is applied *after* the driving forces, as a pure reduction of speed
along the direction of the provisional velocity u*::

    |u|_new = max(|u*| - dt * a_f, 0)

so a layer whose driving force is below friction stays exactly at rest, and a
sliding mass comes to a true stop instead of oscillating about zero.
"""
import numpy as np
from numba import njit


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


@njit(cache=True, inline="always")
def stopping_factor(speed, deceleration, dt):
    """Factor in [0, 1] by which friction scales a provisional velocity of magnitude ``speed``.

    ``max(speed - dt * deceleration, 0) / speed``, and 0 for a mass at rest.
    """
    if speed <= 0.0:
        return 0.0
    reduced = speed - dt * deceleration
    if reduced <= 0.0:
        return 0.0
    return reduced / speed
