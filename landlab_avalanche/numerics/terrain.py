"""Slope angles and the bed metric drawn from a DEM on a horizontal raster.

The bed is the surface ``z = b(X, Y)`` over the horizontal grid coordinates
(X, Y).  With ``b_X, b_Y`` its gradient and ``|grad b|^2 = b_X^2 + b_Y^2``:

* bed inclination: ``cos(beta) = 1 / sqrt(1 + |grad b|^2)``; a cell of
  horizontal area ``dX dY`` has bed area ``dX dY / cos(beta)``;
* metric of the bed in (X, Y): ``g_ij = delta_ij + b_i b_j``, inverse
  ``g^ij = delta_ij - b_i b_j cos^2(beta)``;
* bed-parallel axes: x is the bed tangent above the grid's X direction and y
  the bed tangent orthogonal to it; ``zeta`` and ``theta`` are their angles to
  the horizontal (positive where the bed descends), so that
  ``cos^2(beta) = 1 - sin^2(zeta) - sin^2(theta)``:
  ``sin(zeta) = -b_X / sqrt(1 + b_X^2)``,
  ``sin(theta) = -b_Y cos(beta) / sqrt(1 + b_X^2)``;
* curvature enters the momentum equations through the Christoffel symbols of
  the metric, ``Gamma^k_ij = b_k b_ij cos^2(beta)``.

Derivatives are central differences; next to a closed node (a wall, whose
elevation may be a nodata value) they are one-sided, and zero where a node has
no usable neighbour in that direction.  On any plane they are exact.
"""
import numpy as np

CLOSED = 4


def _first_and_second(z, valid, spacing, axis):
    """First and second derivative of z along one axis, honouring invalid neighbours."""
    zp = np.roll(z, -1, axis=axis)
    zm = np.roll(z, 1, axis=axis)
    vp = np.roll(valid, -1, axis=axis)
    vm = np.roll(valid, 1, axis=axis)
    n = z.shape[axis]
    idx = np.arange(n)
    edge_hi = (idx == n - 1).reshape((-1, 1) if axis == 0 else (1, -1))
    edge_lo = (idx == 0).reshape((-1, 1) if axis == 0 else (1, -1))
    vp = vp & ~edge_hi & valid
    vm = vm & ~edge_lo & valid
    zp = np.where(vp, zp, 0.0)
    zm = np.where(vm, zm, 0.0)
    zc = np.where(valid, z, 0.0)
    both = vp & vm
    first = np.where(
        both,
        (zp - zm) / (2.0 * spacing),
        np.where(vp, (zp - zc) / spacing, np.where(vm, (zc - zm) / spacing, 0.0)),
    )
    second = np.where(both, (zp - 2.0 * zc + zm) / spacing**2, 0.0)
    return first, second, vp, vm


def bed_geometry(elevation, status, dx, dy):
    """Gradient, curvature and metric of the bed at every node.

    Parameters
    ----------
    elevation : ndarray of shape (n_rows, n_cols)
        Bed elevation b (m), rows from south to north.
    status : ndarray of shape (n_rows, n_cols)
        Landlab node status; closed nodes (4) are not used in differences.
    dx, dy : float
        Horizontal node spacing along X (columns) and Y (rows) (m).

    Returns
    -------
    dict of ndarray
        ``b_x, b_y`` (-), ``b_xx, b_xy, b_yy`` (1/m), ``cos_beta``,
        ``beta``, ``zeta``, ``theta`` (rad).

    Examples
    --------
    A plane rising 1 m per 1 m toward +X is inclined at 45 degrees:

    >>> import numpy as np
    >>> from landlab_avalanche.numerics.terrain import bed_geometry
    >>> z = np.tile(np.arange(4.0), (3, 1))
    >>> geo = bed_geometry(z, np.zeros((3, 4), dtype=int), 1.0, 1.0)
    >>> round(float(np.degrees(geo["beta"][1, 1])), 6)
    45.0
    >>> round(float(np.degrees(geo["zeta"][1, 1])), 6)  # rises toward +x: negative
    -45.0
    """
    z = np.asarray(elevation, dtype=float)
    valid = np.asarray(status) != CLOSED
    b_x, b_xx, _, _ = _first_and_second(z, valid, dx, axis=1)
    b_y, b_yy, vpy, vmy = _first_and_second(z, valid, dy, axis=0)
    # cross derivative: central difference of b_x along Y where both neighbours are valid
    bxp = np.roll(b_x, -1, axis=0)
    bxm = np.roll(b_x, 1, axis=0)
    b_xy = np.where(vpy & vmy, (bxp - bxm) / (2.0 * dy), 0.0)
    grad2 = b_x**2 + b_y**2
    cos_beta = 1.0 / np.sqrt(1.0 + grad2)
    sin_zeta = -b_x / np.sqrt(1.0 + b_x**2)
    sin_theta = -b_y * cos_beta / np.sqrt(1.0 + b_x**2)
    return {
        "b_x": b_x,
        "b_y": b_y,
        "b_xx": b_xx,
        "b_xy": b_xy,
        "b_yy": b_yy,
        "cos_beta": cos_beta,
        "beta": np.arctan(np.sqrt(grad2)),
        "zeta": np.arcsin(sin_zeta),
        "theta": np.arcsin(sin_theta),
    }
