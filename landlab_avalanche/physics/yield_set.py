"""The yield set of the earth-pressure law: a convex, isotropic set of in-plane tensors K.

Under the yield-criterion law every in-plane stress ``0.5 g_z h**2 K`` lies on
the boundary of one set of dimensionless in-plane tensors (2 x 2 symmetric,
in an orthonormal frame of the bed),

    K is admissible  iff  f(k1, k2, 1) <= 0  and  k_min <= k1, k2 <= k_max,

with (k1, k2) the eigenvalues of K and ``f`` the three-dimensional criterion
(cohesionless, compression positive) evaluated on the principal stresses
(k1, k2, 1): the criterion cut by the plane sigma_zz = 1 (the lithostatic
normal stress, which K is scaled by).  The set is convex (a convex cone cut
by a plane, intersected with a box on the eigenvalues), *spectral* (it
depends on the eigenvalues only, symmetric under k1 <-> k2) and contains
K = I strictly.  The criteria, with s = sin(phi):

==============================  ========================================================
criterion                       f(sigma) <= 0
==============================  ========================================================
``drucker_prager_*``            sqrt(J2) <= upsilon I1 / 3, upsilon of the cone
                                (``yield_criteria.generalized_friction_coefficient``)
``mohr_coulomb``                sigma_max - sigma_min <= s (sigma_max + sigma_min)
``matsuoka_nakai``              I1 I2 / I3 <= (9 - s**2) / (1 - s**2)
``lade_duncan``                 I1**3 / I3 <= (3 - s)**3 / ((1 + s) (1 - s)**2)
==============================  ========================================================

Each is the criterion whose ``upsilon`` the module ``yield_criteria``
solves for, so the law's K at every strain-rate shape lies on the boundary of
the set.  :func:`yield_set_table` tabulates half of that boundary (k1 >= k2)
for the compiled projection of ``_yield_set.pxd``, whose Python entry points
are :func:`project`, :func:`project_pair` and :func:`support`.
"""
import numbers

import numpy as np

from .._validation import acute_angle, as_number, show
from ._yield_set import project, project_pair, support
from .yield_criteria import check_criterion, generalized_friction_coefficient

__all__ = ["criterion_function", "project", "project_pair", "section_extremes", "support", "yield_set_table"]

#: Width (in the bisection parameter, the distance from K = I in the (k1, k2) plane) to which each
#: vertex of :func:`yield_set_table` is bisected.
BISECTION_TOLERANCE = 1e-13


def criterion_function(criterion, internal_friction_angle):
    """The criterion as a function ``f(k1, k2)`` of in-plane principal values, with sigma_zz = 1.

    Parameters
    ----------
    criterion : str
        One of ``yield_criteria.YIELD_CRITERIA``.
    internal_friction_angle : float
        phi (deg), strictly between 0 and 90.

    Returns
    -------
    callable
        ``f(k1, k2)`` on arrays of principal values (-), <= 0 where the stress
        (k1, k2, 1) is admissible.  Its scale is not normalised (only its sign
        is meaningful); it is valid for positive principal values, which the
        set's box k_min > 0 ensures.

    Examples
    --------
    >>> from landlab_avalanche.physics.yield_set import criterion_function
    >>> f = criterion_function("mohr_coulomb", 30.0)
    >>> bool(f(1.0, 1.0) < 0.0), bool(f(3.1, 1.0) > 0.0)  # the boundary is at k1 = (1 + sin 30) / (1 - sin 30) = 3
    (True, True)
    """
    check_criterion(criterion)
    phi = np.radians(acute_angle("internal_friction_angle", internal_friction_angle))
    s = np.sin(phi)
    if criterion.startswith("drucker_prager"):
        upsilon = float(generalized_friction_coefficient(np.degrees(phi), criterion))

        def f(k1, k2):
            j2 = ((k1 - k2) ** 2 + (k2 - 1.0) ** 2 + (1.0 - k1) ** 2) / 6.0
            return np.sqrt(j2) - upsilon * (k1 + k2 + 1.0) / 3.0

    elif criterion == "mohr_coulomb":

        def f(k1, k2):
            largest = np.maximum(np.maximum(k1, k2), 1.0)
            smallest = np.minimum(np.minimum(k1, k2), 1.0)
            return largest - smallest - s * (largest + smallest)

    elif criterion == "matsuoka_nakai":
        kappa = (9.0 - s * s) / (1.0 - s * s)

        def f(k1, k2):  # I1 I2 - kappa I3 (I3 = k1 k2 > 0)
            return (k1 + k2 + 1.0) * (k1 * k2 + k1 + k2) - kappa * k1 * k2

    else:  # lade_duncan
        kappa = (3.0 - s) ** 3 / ((1.0 + s) * (1.0 - s) ** 2)

        def f(k1, k2):  # I1^3 - kappa I3
            return (k1 + k2 + 1.0) ** 3 - kappa * k1 * k2

    return f


def _check_bounds(k_min, k_max):
    k_min = as_number("k_min", k_min, "(-)")
    k_max = as_number("k_max", k_max, "(-)")
    if not 0.0 < k_min < 1.0:
        raise ValueError(f"k_min: must lie strictly between 0 and 1 (K = I inside the set), got {show(k_min)}")
    if not (1.0 < k_max < np.inf):
        raise ValueError(f"k_max: must be finite and > 1 (K = I inside the set), got {show(k_max)}")
    return k_min, k_max


def _check_count(n):
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Integral) or n < 3:
        raise ValueError(f"n: must be an integer >= 3 (vertices of the half boundary), got {show(n)}")
    return int(n)


def yield_set_table(criterion, internal_friction_angle, k_min, k_max, n=1024):
    """Vertices of half the boundary of the yield set, for the compiled projection.

    Parameters
    ----------
    criterion : str
        One of ``yield_criteria.YIELD_CRITERIA``.
    internal_friction_angle : float
        phi (deg), strictly between 0 and 90.
    k_min, k_max : float
        Bounds (-) of the eigenvalues of K, ``0 < k_min < 1 < k_max``, finite.
    n : int, optional
        Number of vertices, >= 3.

    Returns
    -------
    ndarray of shape (n, 2), C-contiguous float64
        Vertices (k1, k2), k1 >= k2, of the boundary of the set below the
        diagonal (-), in order of the polar angle about (1, 1), uniform from
        -3 pi / 4 (isotropic extension, k1 = k2 smallest) to pi / 4 (isotropic
        compression, k1 = k2 largest), both ends included (exactly on the
        diagonal).  Each vertex is the farthest admissible point of its ray
        from (1, 1): on the box, exactly, where the criterion still holds
        there; else the criterion's boundary, bisected between (1, 1) and the
        box to :data:`BISECTION_TOLERANCE` (inside by at most that).  So the
        polygon through them is inscribed in the set, and follows the box
        where the box cuts the criterion.

    Notes
    -----
    The polygon cuts the set's corners (criterion meeting box, the edges of
    Mohr-Coulomb's section) by up to about the polar step times the distance
    from (1, 1), unless a ray hits the corner: Mohr-Coulomb's corners lie at
    polar angles -pi/2 and 0, on a vertex when ``n - 1`` is a multiple of 4.

    Examples
    --------
    >>> from landlab_avalanche.physics.yield_set import section_extremes, yield_set_table
    >>> table = yield_set_table("matsuoka_nakai", 35.0, 0.05, 20.0)
    >>> table.shape, table.flags["C_CONTIGUOUS"], bool(table[0, 0] == table[0, 1])
    ((1024, 2), True, True)
    >>> [round(k, 4) for k in section_extremes(table)]  # the 1-D (plane-strain) range of K_xx
    [0.2217, 4.5111]
    >>> yield_set_table("drucker_prager_compression", 35.0, 0.05, 20.0)[-1].tolist()  # clipped by k_max
    [20.0, 20.0]
    """
    f = criterion_function(criterion, internal_friction_angle)
    k_min, k_max = _check_bounds(k_min, k_max)
    n = _check_count(n)
    angle = -0.75 * np.pi + np.pi * np.arange(n) / (n - 1)
    ex, ey = np.cos(angle), np.sin(angle)
    ex[0] = ey[0] = -np.sqrt(0.5)  # the two ends exactly on the diagonal
    ex[-1] = ey[-1] = np.sqrt(0.5)
    # Where each ray leaves the box (exactly), and whether the criterion still holds there.
    reach = np.minimum(_box_reach(ex, k_min, k_max), _box_reach(ey, k_min, k_max))
    k1, k2 = _on_box(ex, reach, k_min, k_max), _on_box(ey, reach, k_min, k_max)
    box_bound = f(k1, k2) <= 0.0
    # Elsewhere the criterion bounds the ray first: bisect it between (1, 1) and the box.
    lo, hi = np.zeros(n), reach.copy()
    for _ in range(int(np.ceil(np.log2(reach.max() / BISECTION_TOLERANCE)))):
        mid = 0.5 * (lo + hi)
        inside = f(1.0 + mid * ex, 1.0 + mid * ey) <= 0.0
        lo = np.where(inside, mid, lo)
        hi = np.where(inside, hi, mid)
    k1 = np.where(box_bound, k1, 1.0 + lo * ex)
    k2 = np.where(box_bound, k2, 1.0 + lo * ey)
    return np.ascontiguousarray(np.stack([k1, k2], axis=1), dtype=np.float64)


def _box_reach(e, k_min, k_max):
    """Distance from 1 along the direction component ``e`` to the bound it meets (inf where e = 0)."""
    bound = np.where(e > 0.0, k_max - 1.0, k_min - 1.0)
    return np.divide(bound, e, out=np.full_like(e, np.inf), where=e != 0.0)


def _on_box(e, reach, k_min, k_max):
    """The coordinate ``1 + reach e`` of the box point of each ray, exactly the bound where it binds."""
    k = np.clip(1.0 + reach * e, k_min, k_max)
    binding = reach == _box_reach(e, k_min, k_max)
    return np.where(binding, np.where(e > 0.0, k_max, k_min), k)


def section_extremes(table):
    """Smallest and largest eigenvalue over the set: the range of K_xx in one-dimensional flow.

    A 1-D (plane-strain) flow has D_yy = 0; the associated stress then takes
    the smallest k1 of the set in extension and the largest in compression.

    Parameters
    ----------
    table : array_like of shape (n, 2)
        A table of :func:`yield_set_table`.

    Returns
    -------
    tuple of float
        (smallest, largest) eigenvalue (-) over the tabulated set: the smallest
        k2 and the largest k1 of the table (the set is symmetric, so these are
        also the extremes of k1 alone).

    Examples
    --------
    >>> from landlab_avalanche.physics.yield_set import section_extremes, yield_set_table
    >>> [round(k, 4) for k in section_extremes(yield_set_table("mohr_coulomb", 35.0, 0.05, 20.0))]
    [0.271, 3.6902]
    """
    table = np.asarray(table, dtype=float)
    if table.ndim != 2 or table.shape[1] != 2 or table.shape[0] < 2:
        raise ValueError(f"table: must be an array of shape (n, 2), n >= 2, got shape {table.shape}")
    return float(table[:, 1].min()), float(table[:, 0].max())
