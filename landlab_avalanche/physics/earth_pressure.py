"""Earth-pressure coefficients K_x, K_y: yield-criterion law, Savage-Hutter, hydrostatic.

The depth-integrated lateral pressure on a face normal to the bed-parallel
direction x is ``0.5 * K_x * rho * g_z * h**2`` (and likewise with K_y), with
``g_z = g cos(beta)`` the bed-normal gravity.

Yield-criterion law (``earth_pressure="yield_criterion"``, our reading of
Fei et al. 2016).  From the depth-averaged velocity (u, v)::

    gd_xx = 2 du/dx,  gd_yy = 2 dv/dy,  gd_zz = -(gd_xx + gd_yy),  gd_xy = du/dy + dv/dx
    |gd|^2 = 0.5 (gd_xx^2 + gd_yy^2 + gd_zz^2 + 2 gd_xy^2)
    gh_ij = gd_ij / sqrt(|gd|^2 + gd_0^2)
    K_x = (1 - upsilon gh_xx) / (1 - upsilon gh_zz),  K_y = (1 - upsilon gh_yy) / (1 - upsilon gh_zz)

clipped to ``[K_min, K_max]``; a non-positive numerator gives K_min and a
non-positive denominator K_max.  upsilon comes from
:mod:`landlab_avalanche.physics.yield_criteria`.  At rest K = 1; in 1D extension
K = (1 - upsilon) / (1 + upsilon), in 1D compression the inverse.

Savage-Hutter (``earth_pressure="savage_hutter"``, valid for delta <= phi)::

    K_x = 2 / cos^2(phi) * (1 -+ sqrt(1 - cos^2(phi) / cos^2(delta))) - 1
    K_y = 0.5 * (K_x + 1 -+ sqrt((K_x - 1)^2 + 4 tan^2(delta)))

with the upper sign (active) where du/dx >= 0 (resp. dv/dy >= 0) and the lower
(passive) otherwise.

As a tensor law (``yield_criterion_tensor``) the yield criterion gives, in
any orthonormal bed frame, ``K_ij = (delta_ij - upsilon gh_ij) / (1 - upsilon gh_zz)``
with the shear ``K_xy = -upsilon gh_xy / (1 - upsilon gh_zz)``, clipped on
its principal values: it turns with the frame.  Savage-Hutter's K_x, K_y
belong to the local downslope and cross-slope axes (the component builds
the tensor in that frame from the bed gradient).

In the component the lateral pressure is split.  Its part at K = 1 acts as
a cell force; the deviatoric part ``0.5 (K - I) rho g_z h**2`` is evaluated
as a bed tensor on each face between two cells with that face's velocity
gradient (across it from the two cells' velocities, along it from their
centred derivatives) and its normal traction is applied as internal friction
between them: it opposes their relative velocity across the face and can
stop it but never drive or reverse it.  The law dissipates in total, not
face by face, so where its stress would drive a face's motion (lateral
pressure at a front spreading sideways while it compresses downslope) that
face exchanges nothing (see
``landlab_avalanche.numerics.exchange.deviatoric_exchange``).  Two cells at
rest exchange nothing, so a deposit stays at rest.  The time step takes the
law's largest K (``largest_yield_criterion_k``, ``largest_savage_hutter_k``)
for the pressure wave speed.

Hydrostatic (``earth_pressure="hydrostatic"``): K_x = K_y = 1.  ``"none"``:
K_x = K_y = 0, no lateral pressure at all (pressureless flow, used by the
energy-line check).
"""
from typing import NamedTuple

import numpy as np

from ._earth_pressure import SH_DEAD_BAND  # noqa: F401  (re-exported: the dead band of savage_hutter_k)
from ._earth_pressure import k_of_savage_hutter as savage_hutter_k
from ._earth_pressure import k_of_yield_criterion as yield_criterion_k
from ._earth_pressure import k_tensor_of_yield_criterion as yield_criterion_tensor
from ._earth_pressure import savage_hutter_k_many, yield_k_many

class EarthPressureLaw(NamedTuple):
    """One earth-pressure law: how the scheme applies it, and the keywords of AvalancheFlow it reads.

    ``exchange`` is the law's code in the capped face exchange of
    :mod:`landlab_avalanche.numerics.exchange` (0: K is constant and nothing
    is exchanged); ``k`` the constant K (None where K varies with the
    strain rate); ``keywords`` the parameters of
    :mod:`landlab_avalanche.parameters` the law reads besides the bed's.
    """

    exchange: int
    k: float
    keywords: tuple


#: The one registry of the earth-pressure laws, by name (AvalancheFlow's ``earth_pressure``).
EARTH_PRESSURE_LAWS = {
    "yield_criterion": EarthPressureLaw(1, None, (
        "internal_friction_angle", "yield_criterion", "stress_solve", "k_min", "k_max",
        "strain_rate_regularization", "cohesion", "upsilon_max")),
    "savage_hutter": EarthPressureLaw(2, None, ("internal_friction_angle", "basal_friction_angle")),
    "hydrostatic": EarthPressureLaw(0, 1.0, ()),
    "none": EarthPressureLaw(0, 0.0, ()),
}
EARTH_PRESSURE_MODELS = tuple(EARTH_PRESSURE_LAWS)

#: How the yield-criterion law is solved (AvalancheFlow's ``stress_solve``): the associated law on its
#: yield set, implicitly (numerics.plastic), or the pointwise law capped face by face (numerics.exchange).
STRESS_SOLVES = ("implicit", "capped")

# The laws of one cell are compiled (``_earth_pressure.pxd``, inlined into the kernels):
# ``yield_criterion_k(gd_xx, gd_yy, gd_xy, table, gamma0, k_min, k_max, cohesion_ratio=0, upsilon_max=1)``,
# ``yield_criterion_tensor`` (same arguments) and ``savage_hutter_k(dudx, dvdy, cos2_phi, tan_delta)``.


def check_k_bounds(k_min, k_max):
    """Require 0 < k_min <= 1 <= k_max: K = 1 at rest must lie within the clipping bounds."""
    if not (0.0 < k_min <= 1.0 <= k_max and np.isfinite(k_max)):
        raise ValueError(
            f"k_min, k_max: need 0 < k_min <= 1 <= k_max, finite (K = 1 at rest); got k_min={k_min}, k_max={k_max}"
        )


def largest_yield_criterion_k(table, k_min, k_max, upsilon_max=None, samples=400):
    """Largest K_x (and K_y) the yield-criterion law can reach, over all strain rates (-).

    K depends only on the direction of the strain-rate tensor once its size is
    well above gd_0, and grows toward that limit with the size, so the supremum
    is sought over directions of (gd_xx, gd_yy, gd_xy) on a ``samples`` x
    ``samples / 2`` latitude-longitude net (gd_0 -> 0), clipped to ``k_max``.
    With cohesion, upsilon may rise to ``upsilon_max``: give it to include that.
    This bounds the pressure wave speed ``sqrt(K g_z h)`` for the time step:
    with a small gd_0, K can switch from its active to its passive value
    within one step.

    Examples
    --------
    In plane strain the passive value is (1 + upsilon) / (1 - upsilon), 3 for
    upsilon = 0.5; a compression in x with some extension in y as well as in z
    gives more:

    >>> from landlab_avalanche.physics.yield_criteria import upsilon_table
    >>> from landlab_avalanche.physics.earth_pressure import largest_yield_criterion_k
    >>> table = upsilon_table(30.0, "drucker_prager_plane_strain")  # upsilon = 0.5 for every shape
    >>> round(float(largest_yield_criterion_k(table, 0.05, 20.0)), 3)
    3.186
    >>> float(largest_yield_criterion_k(table, 0.05, 2.0))  # clipped
    2.0
    """
    lat = np.linspace(-0.5 * np.pi, 0.5 * np.pi, samples // 2 + 1)
    lon = np.linspace(0.0, 2.0 * np.pi, samples + 1)
    lat, lon = np.meshgrid(lat, lon)
    gxx = np.ascontiguousarray(np.cos(lat) * np.cos(lon)).ravel()
    gyy = np.ascontiguousarray(np.cos(lat) * np.sin(lon)).ravel()
    gxy = np.ascontiguousarray(np.sin(lat)).ravel()
    kx = np.empty_like(gxx)
    ky = np.empty_like(gxx)
    largest = 1.0
    ratios = (0.0,) if upsilon_max is None else (0.0, np.inf)
    for ratio in ratios:
        yield_k_many(
            gxx, gyy, gxy, table, 1e-150, float(k_min), float(k_max), ratio,
            1.0 if upsilon_max is None else float(upsilon_max), kx, ky,
        )
        largest = max(largest, kx.max(), ky.max())
    return largest


def largest_savage_hutter_k(cos2_phi, tan_delta):
    """Largest Savage-Hutter K (-): the passive K_x or K_y at the largest tan(delta) given (-)."""
    return max(savage_hutter_k(-1.0, -1.0, float(cos2_phi), float(np.max(tan_delta))))


def earth_pressure_coefficients(
    dudx,
    dvdy,
    dudy=0.0,
    dvdx=0.0,
    internal_friction_angle=35.0,
    yield_criterion="matsuoka_nakai",
    strain_rate_regularization=1e-3,
    k_min=0.05,
    k_max=20.0,
    cohesion=0.0,
    mean_pressure=np.inf,
    upsilon_max=0.95,
):
    """K_x, K_y of the yield-criterion law from velocity gradients.

    Parameters
    ----------
    dudx, dvdy, dudy, dvdx : float or array_like
        Bed-parallel velocity gradients (1/s).
    internal_friction_angle : float
        phi (deg).
    yield_criterion : str
        One of :data:`~landlab_avalanche.physics.YIELD_CRITERIA`.
    strain_rate_regularization : float
        gd_0 (1/s), > 0, regularises the state of rest.
    k_min, k_max : float
        Positive clipping bounds of K (-).
    cohesion, mean_pressure, upsilon_max : float, optional
        Cohesion c (Pa), mean pressure P (Pa) and cap of upsilon (-), see
        :func:`~landlab_avalanche.physics.generalized_friction_coefficient`.

    Returns
    -------
    (ndarray, ndarray)
        K_x, K_y (-).

    Examples
    --------
    1D extension with plane-strain Drucker-Prager gives the Rankine active value
    (1 - sin phi) / (1 + sin phi), 1/3 at phi = 30 deg:

    >>> from landlab_avalanche.physics import earth_pressure_coefficients
    >>> kx, ky = earth_pressure_coefficients(1.0, 0.0, internal_friction_angle=30.0,
    ...     yield_criterion="drucker_prager_plane_strain", strain_rate_regularization=1e-9)
    >>> round(float(kx), 4)
    0.3333
    >>> kx, ky = earth_pressure_coefficients(0.0, 0.0)  # at rest
    >>> float(kx), float(ky)
    (1.0, 1.0)
    """
    from .yield_criteria import upsilon_table

    if not strain_rate_regularization > 0.0:
        raise ValueError(
            f"strain_rate_regularization: must be > 0 1/s (got {strain_rate_regularization})"
        )
    check_k_bounds(k_min, k_max)
    table = upsilon_table(internal_friction_angle, yield_criterion)
    a, b, c, d = np.broadcast_arrays(*(np.asarray(q, dtype=float) for q in (dudx, dvdy, dudy, dvdx)))
    shape = a.shape
    gxx = np.ascontiguousarray(2.0 * a).ravel()
    gyy = np.ascontiguousarray(2.0 * b).ravel()
    gxy = np.ascontiguousarray(c + d).ravel()
    kx = np.empty_like(gxx)
    ky = np.empty_like(gxx)
    ratio = 0.0
    if cohesion > 0.0:
        ratio = float(cohesion) / np.tan(np.radians(internal_friction_angle)) / float(mean_pressure)
    yield_k_many(
        gxx, gyy, gxy, table, float(strain_rate_regularization), float(k_min), float(k_max), ratio,
        float(upsilon_max), kx, ky,
    )
    return kx.reshape(shape), ky.reshape(shape)


def savage_hutter_coefficients(internal_friction_angle, basal_friction_angle, dudx=1.0, dvdy=1.0):
    """Savage-Hutter earth-pressure coefficients K_x, K_y.

    Parameters
    ----------
    internal_friction_angle : float
        phi (deg), strictly between 0 and 90.
    basal_friction_angle : float or array_like
        delta (deg), with 0 <= delta <= phi.
    dudx, dvdy : float or array_like, optional
        Only their signs matter: >= 0 selects the active, < 0 the passive state.

    Returns
    -------
    (ndarray, ndarray)
        K_x, K_y (-).

    Examples
    --------
    With delta = 0 these are the Rankine values (1 -+ sin phi) / (1 +- sin phi):

    >>> from landlab_avalanche.physics import savage_hutter_coefficients
    >>> kx, ky = savage_hutter_coefficients(30.0, 0.0, dudx=1.0, dvdy=1.0)
    >>> round(float(kx), 4), round(float(ky), 4)
    (0.3333, 0.3333)
    >>> kx, ky = savage_hutter_coefficients(30.0, 0.0, dudx=-1.0, dvdy=-1.0)
    >>> round(float(kx), 4), round(float(ky), 4)
    (3.0, 3.0)
    """
    phi = float(internal_friction_angle)
    delta = np.asarray(basal_friction_angle, dtype=float)
    if not 0.0 < phi < 90.0:
        raise ValueError(f"internal_friction_angle: must lie strictly between 0 and 90 deg (got {phi})")
    if np.any(delta < 0.0) or np.any(delta > phi):
        raise ValueError(
            "basal_friction_angle: the Savage-Hutter coefficients need 0 <= delta <= phi "
            f"(phi = {phi} deg, delta up to {np.max(delta)} deg)"
        )
    a, b, dl = np.broadcast_arrays(np.asarray(dudx, float), np.asarray(dvdy, float), delta)
    shape = a.shape
    kx = np.empty(a.size)
    ky = np.empty(a.size)
    savage_hutter_k_many(
        np.ascontiguousarray(a).ravel(),
        np.ascontiguousarray(b).ravel(),
        np.cos(np.radians(phi)) ** 2,
        np.tan(np.radians(np.ascontiguousarray(dl).ravel())),
        kx,
        ky,
    )
    return kx.reshape(shape), ky.reshape(shape)
