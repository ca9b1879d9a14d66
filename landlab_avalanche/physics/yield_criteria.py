"""The generalized friction coefficient upsilon from three-dimensional yield criteria.

Under the constitutive law used by :class:`~landlab_avalanche.AvalancheFlow`,

    p_ii = P (1 - upsilon * gh_ii),

the stress deviator is coaxial with the normalised strain rate ``gh`` and
``sqrt(J2) / P = upsilon``: upsilon is the stress ratio at yield, at the Lode
angle fixed by the *shape* of the strain rate.  The shape is measured by

    e3 = gh_1 * gh_2 * gh_3,   with  sum(gh_i) = 0  and  0.5 * sum(gh_i**2) = 1,

which runs from ``-2 / (3 sqrt 3)`` (triaxial compression, TC) through 0
(plane strain, PS: every one-dimensional flow) to ``+2 / (3 sqrt 3)``
(triaxial extension, TE).  With principal stresses ``s_i = P (1 - upsilon gh_i)``
the invariants are ``I1 = 3P``, ``I2 = P**2 (3 - upsilon**2)`` and
``I3 = P**3 (1 - upsilon**2 - e3 upsilon**3)``.  Each criterion below is solved
for upsilon (cohesionless, c = 0):

=============================== ===========================================================
criterion                       upsilon
=============================== ===========================================================
``drucker_prager_compression``  2 sqrt(3) sin(phi) / (3 - sin(phi))  (cone through TC)
``drucker_prager_extension``    2 sqrt(3) sin(phi) / (3 + sin(phi))  (cone through TE)
``drucker_prager_plane_strain`` sin(phi)                             (matches PS)
``mohr_coulomb``                sin(phi) / (cos(t) + sin(t) sin(phi) / sqrt 3),
                                Lode angle t with sin(3t) = (3 sqrt 3 / 2) e3
``matsuoka_nakai``              root in (0, 1/max gh) of k e3 u**3 + (k - 3) u**2 - (k - 9),
                                k = (9 - sin^2 phi) / (1 - sin^2 phi)
``lade_duncan``                 root in (0, 1/max gh) of e3 u**3 + u**2 - (1 - 27 / k),
                                k = (3 - sin phi)^3 / ((1 + sin phi)(1 - sin phi)^2)
=============================== ===========================================================

The Lode-dependent criteria (Mohr-Coulomb, Matsuoka-Nakai, Lade-Duncan) are
evaluated cell by cell from the current strain-rate shape; the compiled kernels
use a table of upsilon(e3) built from :func:`generalized_friction_coefficient`.
"""
import numpy as np

from .._validation import show

#: Lode shape parameter of triaxial compression, plane strain and triaxial extension.
E3_TRIAXIAL_COMPRESSION = -2.0 / (3.0 * np.sqrt(3.0))
E3_PLANE_STRAIN = 0.0
E3_TRIAXIAL_EXTENSION = 2.0 / (3.0 * np.sqrt(3.0))

YIELD_CRITERIA = (
    "drucker_prager_compression",
    "drucker_prager_extension",
    "drucker_prager_plane_strain",
    "mohr_coulomb",
    "matsuoka_nakai",
    "lade_duncan",
)

#: Criteria whose upsilon depends on the Lode angle (strain-rate shape).
LODE_DEPENDENT = ("mohr_coulomb", "matsuoka_nakai", "lade_duncan")


def check_criterion(criterion):
    """Refuse a name that is not one of :data:`YIELD_CRITERIA` (a one-line ValueError naming ``yield_criterion``).

    Examples
    --------
    >>> from landlab_avalanche.physics.yield_criteria import check_criterion
    >>> check_criterion("mohr_coulomb")
    >>> check_criterion("tresca")
    Traceback (most recent call last):
    ...
    ValueError: yield_criterion: unknown criterion 'tresca'; valid criteria are drucker_prager_compression, drucker_prager_extension, drucker_prager_plane_strain, mohr_coulomb, matsuoka_nakai, lade_duncan
    """
    if criterion not in YIELD_CRITERIA:
        raise ValueError(
            f"yield_criterion: unknown criterion {show(criterion)}; "
            f"valid criteria are {', '.join(YIELD_CRITERIA)}"
        )


def _check_angle(name, angle):
    angle = np.asarray(angle, dtype=float)
    if not np.all(np.isfinite(angle)) or np.any(angle <= 0.0) or np.any(angle >= 90.0):
        raise ValueError(
            f"{name}: friction angles must lie strictly between 0 and 90 degrees "
            f"(got {angle if angle.ndim == 0 else 'values from %g to %g' % (np.nanmin(angle), np.nanmax(angle))})"
        )
    return angle


def lode_shape_parameter(principal_values):
    """Shape parameter e3 of a traceless tensor from its principal values.

    The principal values are normalised so that ``0.5 * sum(v**2) = 1`` and
    ``e3`` is their product.

    Parameters
    ----------
    principal_values : array_like of shape (..., 3)
        Principal values of a traceless tensor (any units).

    Returns
    -------
    ndarray
        e3, between -2/(3 sqrt 3) (triaxial compression) and +2/(3 sqrt 3)
        (triaxial extension); 0 for plane strain and for a zero tensor.

    Examples
    --------
    >>> from landlab_avalanche.physics import lode_shape_parameter
    >>> round(float(lode_shape_parameter([2.0, -1.0, -1.0])), 4)  # stretching along 1: TE
    0.3849
    >>> round(float(lode_shape_parameter([-2.0, 1.0, 1.0])), 4)  # shortening along 1: TC
    -0.3849
    >>> float(lode_shape_parameter([1.0, 0.0, -1.0]))
    0.0
    """
    v = np.asarray(principal_values, dtype=float)
    norm = np.sqrt(0.5 * np.sum(v**2, axis=-1))
    safe = np.where(norm > 0.0, norm, 1.0)
    e3 = np.prod(v, axis=-1) / safe**3
    return np.where(norm > 0.0, e3, 0.0) + 0.0  # no negative zero


def _largest_principal(e3):
    """Largest normalised principal value for shape e3 (0.5*sum v^2 = 1, sum v = 0)."""
    # Principal values of a traceless tensor with J2 = 1: (2/sqrt 3) cos(angle + 2 pi k / 3)
    # with cos(3 angle) = (3 sqrt 3 / 2) e3; the largest is k = 0 with angle in [0, pi/3].
    arg = np.clip(1.5 * np.sqrt(3.0) * e3, -1.0, 1.0)
    angle = np.arccos(arg) / 3.0
    return 2.0 / np.sqrt(3.0) * np.cos(angle)


def _cubic_root(a3, a2, a0, upper):
    """Root in (0, upper) of a3 u^3 + a2 u^2 - a0 = 0 (a0 > 0) by bisection."""
    lo = np.zeros_like(upper)
    hi = upper.copy()
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        f = a3 * mid**3 + a2 * mid**2 - a0
        lo = np.where(f < 0.0, mid, lo)
        hi = np.where(f < 0.0, hi, mid)
    return 0.5 * (lo + hi)


def cohesive_upsilon(upsilon, cohesion_ratio, upsilon_max):
    """upsilon (1 + c cot(phi) / P), capped at ``upsilon_max``; ``cohesion_ratio`` = c cot(phi) / P (-).

    The kernels take the same from ``_earth_pressure.pxd``.
    """
    return np.minimum(np.multiply(upsilon, 1.0 + np.asarray(cohesion_ratio, dtype=float)), upsilon_max)


def generalized_friction_coefficient(
    internal_friction_angle, criterion="matsuoka_nakai", e3=0.0, cohesion=0.0, mean_pressure=np.inf, upsilon_max=0.95
):
    """Generalized friction coefficient upsilon of a yield criterion.

    Parameters
    ----------
    internal_friction_angle : float or array_like
        Internal friction angle phi (deg), strictly between 0 and 90.
    criterion : str, optional
        One of ``YIELD_CRITERIA``.
    e3 : float or array_like, optional
        Strain-rate shape (see the module docstring), between -2/(3 sqrt 3)
        (triaxial compression) and 2/(3 sqrt 3) (triaxial extension); 0 is plane
        strain.  Ignored by the Drucker-Prager cones.
    cohesion : float, optional
        Cohesion c (Pa), >= 0.  It enters as a shift of the mean stress by
        c cot(phi) (exact for Mohr-Coulomb and the Drucker-Prager cones, the
        usual extension for Matsuoka-Nakai and Lade-Duncan):
        ``upsilon_c = upsilon (1 + c cot(phi) / P)``, which grows without bound
        as P -> 0 at a flow front and is therefore capped at ``upsilon_max``.
    mean_pressure : float or array_like, optional
        Mean pressure P (Pa), > 0; only used with cohesion.
    upsilon_max : float, optional
        Cap (-) of the cohesive upsilon, in (0, 1].

    Returns
    -------
    ndarray
        upsilon (-).

    Examples
    --------
    >>> from landlab_avalanche.physics import generalized_friction_coefficient as ups
    >>> round(float(ups(30.0, "drucker_prager_compression")), 4)
    0.6928
    >>> round(float(ups(35.0, "matsuoka_nakai")), 4)  # plane strain
    0.6287
    >>> round(float(ups(30.0, "mohr_coulomb", e3=-2 / 27**0.5)), 4)  # = DP compression
    0.6928
    >>> round(float(ups(30.0, "mohr_coulomb", cohesion=1000.0, mean_pressure=1e6)), 4)  # 0.5 (1 + 0.0017)
    0.5009
    >>> float(ups(30.0, "mohr_coulomb", cohesion=1000.0, mean_pressure=1.0))  # near a front: capped
    0.95
    """
    upsilon = _cohesionless(internal_friction_angle, criterion, e3)
    if cohesion == 0.0:
        return upsilon
    if not (np.isfinite(cohesion) and cohesion > 0.0):
        raise ValueError(f"cohesion: must be finite and >= 0 Pa (got {cohesion})")
    if not 0.0 < upsilon_max <= 1.0:
        raise ValueError(f"upsilon_max: must lie in (0, 1] (got {upsilon_max})")
    pressure = np.asarray(mean_pressure, dtype=float)
    if np.any(~(pressure > 0.0)):
        raise ValueError("mean_pressure: must be > 0 Pa")
    ratio = cohesion / np.tan(np.radians(internal_friction_angle)) / pressure
    return cohesive_upsilon(upsilon, ratio, upsilon_max)


def _cohesionless(internal_friction_angle, criterion, e3):
    """upsilon of a criterion without cohesion (see generalized_friction_coefficient)."""
    check_criterion(criterion)
    phi = np.radians(_check_angle("internal_friction_angle", internal_friction_angle))
    e3 = np.asarray(e3, dtype=float)
    if np.any(np.abs(e3) > E3_TRIAXIAL_EXTENSION * (1.0 + 1e-12)):
        raise ValueError(
            f"e3: strain-rate shape must lie in [{E3_TRIAXIAL_COMPRESSION:.6f}, "
            f"{E3_TRIAXIAL_EXTENSION:.6f}]"
        )
    e3 = np.clip(e3, E3_TRIAXIAL_COMPRESSION, E3_TRIAXIAL_EXTENSION)
    s = np.sin(phi)
    phi, e3 = np.broadcast_arrays(phi, e3)
    s = np.sin(phi)
    if criterion == "drucker_prager_compression":
        return 2.0 * np.sqrt(3.0) * s / (3.0 - s)
    if criterion == "drucker_prager_extension":
        return 2.0 * np.sqrt(3.0) * s / (3.0 + s)
    if criterion == "drucker_prager_plane_strain":
        return np.array(s, dtype=float)
    if criterion == "mohr_coulomb":
        lode = np.arcsin(np.clip(1.5 * np.sqrt(3.0) * e3, -1.0, 1.0)) / 3.0
        return s / (np.cos(lode) + np.sin(lode) * s / np.sqrt(3.0))
    upper = 1.0 / _largest_principal(e3)
    if criterion == "matsuoka_nakai":
        k = (9.0 - s**2) / (1.0 - s**2)
        return _cubic_root(k * e3, k - 3.0, k - 9.0, upper)
    # lade_duncan
    k = (3.0 - s) ** 3 / ((1.0 + s) * (1.0 - s) ** 2)
    return _cubic_root(e3, np.ones_like(e3), 1.0 - 27.0 / k, upper)


def upsilon_table(internal_friction_angle, criterion, n=401):
    """Tabulate upsilon on a uniform grid of the Lode angle for the compiled kernels.

    The Lode angle t, with ``sin(3 t) = (3 sqrt 3 / 2) e3``, runs from -pi/6
    (triaxial compression) to pi/6 (triaxial extension).  upsilon is smooth
    in t, while it is not in e3 at the ends (d t / d e3 is infinite there), so
    linear interpolation in t is accurate everywhere.

    Parameters
    ----------
    internal_friction_angle : float
        phi (deg).
    criterion : str
        One of ``YIELD_CRITERIA``.
    n : int, optional
        Number of table points from triaxial compression to triaxial extension.

    Returns
    -------
    ndarray of shape (n,)
        upsilon at ``t = linspace(-pi/6, pi/6, n)``.

    Examples
    --------
    >>> from landlab_avalanche.physics.yield_criteria import upsilon_table
    >>> t = upsilon_table(30.0, "mohr_coulomb", n=3)
    >>> [round(float(v), 4) for v in t]
    [0.6928, 0.5, 0.4949]
    """
    lode = np.linspace(-np.pi / 6.0, np.pi / 6.0, n)
    e3 = np.sin(3.0 * lode) * 2.0 / (3.0 * np.sqrt(3.0))
    return np.ascontiguousarray(
        generalized_friction_coefficient(internal_friction_angle, criterion, e3), dtype=float
    )
