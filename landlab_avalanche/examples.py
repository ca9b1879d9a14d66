"""Built-in example terrains and releases.

:func:`inclined_plane_to_flat` builds the classical avalanche test terrain: a
planar slope joined to a horizontal run-out by a circular bend, with a release
block near the top.  :func:`plane_to_flat_profile` is its elevation profile.
:func:`mountain_path` is a DEM of the size and shape users bring: a gully
oblique to the grid with nodata margins, as an array to write to a file.
"""
import math

import numpy as np
from landlab import RasterModelGrid

from ._validation import acute_angle as _angle
from ._validation import show
from ._validation import positive as _positive
from ._inputs import core_mask
from .fields import FLOW_DEPTH, TOPOGRAPHY

__all__ = ["inclined_plane_to_flat", "mountain_path", "plane_to_flat_profile"]


def plane_to_flat_profile(x, slope_angle=35.0, slope_length=600.0, bend_radius=100.0):
    """Elevation of a plane joined to flat ground by a circular bend.

    The plane descends toward +x at ``slope_angle`` from ``x = 0`` to
    ``x = slope_length``; a circular arc of radius ``bend_radius``, tangent to
    both, takes the bed down to the flat ground ``z = 0``, which starts at
    ``x = slope_length + bend_radius * sin(slope_angle)``.  ``z`` and ``dz/dx``
    are continuous; the bend lowers the ground by
    ``bend_radius * (1 - cos(slope_angle))``.

    Parameters
    ----------
    x : float or array_like
        Horizontal distance from the top of the plane (m).
    slope_angle : float, optional
        Inclination of the plane (deg), in (0, 90).
    slope_length : float, optional
        Horizontal length of the planar part (m), > 0.
    bend_radius : float, optional
        Radius of curvature of the bend (m), >= 0 (0 gives a sharp kink).

    Returns
    -------
    float or ndarray
        Elevation z (m) above the flat ground.

    Examples
    --------
    >>> from landlab_avalanche.examples import plane_to_flat_profile
    >>> [round(float(z), 3) for z in plane_to_flat_profile([0.0, 100.0, 200.0], 45.0, 100.0, 0.0)]
    [100.0, 0.0, 0.0]
    """
    slope_angle = _angle("slope_angle", slope_angle)
    slope_length = _positive("slope_length", slope_length, "m")
    radius = _positive("bend_radius", bend_radius, "m", allow_zero=True)
    theta = math.radians(slope_angle)
    x = np.asarray(x, dtype=float)
    x_end = slope_length + radius * math.sin(theta)  # start of the flat ground
    top_of_bend = radius * (1.0 - math.cos(theta))
    plane = top_of_bend + (slope_length - x) * math.tan(theta)
    s = np.clip(x_end - x, 0.0, radius)
    bend = radius - np.sqrt(np.maximum(radius * radius - s * s, 0.0))
    z = np.where(x <= slope_length, plane, np.where(x < x_end, bend, 0.0))
    return float(z) if z.ndim == 0 else z


def _overlap(centres, spacing, lo, hi):
    """Fraction of each cell [c - spacing/2, c + spacing/2] covered by [lo, hi]."""
    left = np.maximum(centres - 0.5 * spacing, lo)
    right = np.minimum(centres + 0.5 * spacing, hi)
    return np.clip(right - left, 0.0, None) / spacing


def inclined_plane_to_flat(
    cell_size=5.0,
    slope_angle=35.0,
    slope_length=600.0,
    runout_length=500.0,
    width=300.0,
    bend_radius=100.0,
    release_size=(100.0, 100.0),
    release_thickness=2.0,
):
    """An inclined plane running out onto flat ground, with a release near the top.

    The bed (:func:`plane_to_flat_profile`) descends toward +x (east): a plane
    at ``slope_angle`` from the west edge, a circular bend of radius
    ``bend_radius`` (z and its slope are continuous), then flat ground at
    ``z = 0`` to the east edge.  It is uniform across the slope (along y).

    The release is a block of uniform bed-normal thickness
    ``release_thickness``, ``release_size[0]`` long down the bed and
    ``release_size[1]`` wide, centred across the slope; its upslope edge lies
    ``max(cell_size, 20 m)`` (horizontally) east of the west edge.  Cells cut
    by its outline get the covered fraction of the thickness, so its volume is
    ``release_size[0] * release_size[1] * release_thickness`` whatever the
    cell size.

    The north, south and west edges are closed walls; the east edge is open,
    so mass that runs off the flat ground leaves the domain and is counted in
    :attr:`AvalancheFlow.volume_out`.

    Parameters
    ----------
    cell_size : float, optional
        Horizontal node spacing along x and y (m), > 0.
    slope_angle : float, optional
        Inclination of the plane (deg), in (0, 90).
    slope_length : float, optional
        Horizontal length of the planar part (m).
    runout_length : float, optional
        Horizontal length of the flat ground (m), at least; the domain is
        rounded up to whole cells at its east end.
    width : float, optional
        Width of the domain across the slope (m), rounded to whole cells.
    bend_radius : float, optional
        Radius of the bend between plane and flat ground (m), >= 0.
    release_size : tuple of float, optional
        Length along the bed (downslope) and width (across) of the release (m).
    release_thickness : float, optional
        Bed-normal thickness of the release (m), > 0.

    Returns
    -------
    RasterModelGrid
        With the float64 node fields ``topographic__elevation`` (m) and
        ``avalanche__flow_depth`` (m, bed-normal, the release).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.examples import inclined_plane_to_flat
    >>> grid = inclined_plane_to_flat(cell_size=10.0)
    >>> grid.shape, float(grid.dx)
    ((31, 117), 10.0)
    >>> z = grid.at_node["topographic__elevation"].reshape(grid.shape)
    >>> round(float(np.degrees(np.arctan((z[15, 0] - z[15, 1]) / grid.dx))), 6)
    35.0
    >>> float(z[15, -1])
    0.0

    The release holds 100 m x 100 m x 2 m (a bed-normal depth on bed area
    dx dy / cos(35 deg)):

    >>> h = grid.at_node["avalanche__flow_depth"]
    >>> round(float(h.sum() * grid.dx * grid.dy / np.cos(np.radians(35.0))), 6)
    20000.0
    """
    cell_size = _positive("cell_size", cell_size, "m")
    slope_length = _positive("slope_length", slope_length, "m")
    runout_length = _positive("runout_length", runout_length, "m")
    width = _positive("width", width, "m")
    bend_radius = _positive("bend_radius", bend_radius, "m", allow_zero=True)
    release_thickness = _positive("release_thickness", release_thickness, "m")
    if not isinstance(release_size, (tuple, list, np.ndarray)) or len(release_size) != 2:
        raise ValueError(
            f"release_size: must be two lengths (downslope, across) in m (got {show(release_size)})"
        )
    rel_length = _positive("release_size[0]", release_size[0], "m")
    rel_width = _positive("release_size[1]", release_size[1], "m")
    slope_angle = _angle("slope_angle", slope_angle)
    theta = math.radians(slope_angle)

    total_length = slope_length + bend_radius * math.sin(theta) + runout_length
    n_cols = int(math.ceil(total_length / cell_size - 1e-9)) + 1
    n_rows = int(round(width / cell_size)) + 1
    if n_rows < 3 or n_cols < 3:
        raise ValueError(
            f"cell_size: {cell_size} m leaves fewer than 3 nodes across the domain "
            f"({n_rows} x {n_cols}); use a smaller cell size"
        )
    grid = RasterModelGrid((n_rows, n_cols), xy_spacing=cell_size)
    grid.set_closed_boundaries_at_grid_edges(False, True, True, True)  # east, north, west, south

    x = grid.x_of_node
    y = grid.y_of_node
    z = plane_to_flat_profile(x, slope_angle, slope_length, bend_radius)
    grid.add_field(TOPOGRAPHY, np.asarray(z, dtype=np.float64), at="node")

    # release: bed-parallel length rel_length covers rel_length cos(theta) horizontally
    x0 = max(cell_size, 20.0)
    x1 = x0 + rel_length * math.cos(theta)
    y_mid = 0.5 * (n_rows - 1) * cell_size
    y0, y1 = y_mid - 0.5 * rel_width, y_mid + 0.5 * rel_width
    core_x = (0.5 * cell_size, (n_cols - 1.5) * cell_size)
    core_y = (0.5 * cell_size, (n_rows - 1.5) * cell_size)
    if x1 > slope_length:
        raise ValueError(
            f"release_size: a release {rel_length} m long reaches x = {x1:.1f} m, "
            f"beyond the plane (slope_length = {slope_length} m)"
        )
    if x0 < core_x[0] or y0 < core_y[0] - 1e-9 or y1 > core_y[1] + 1e-9:
        raise ValueError(
            f"release_size: a release {rel_width} m wide does not fit inside the walls of a "
            f"domain {(n_rows - 1) * cell_size} m wide with cell_size {cell_size} m"
        )
    h = release_thickness * _overlap(x, cell_size, x0, x1) * _overlap(y, cell_size, y0, y1)
    h[~core_mask(grid)] = 0.0
    grid.add_field(FLOW_DEPTH, np.asarray(h, dtype=np.float64), at="node")
    return grid


def mountain_path(shape=(439, 517), cell_size=5.0, path_angle=30.0, relief=900.0):
    """A synthetic avalanche path of real size: a concave mountain side with a gully, oblique to the grid.

    The path falls along the direction ``path_angle`` (deg from the grid's x
    axis) from the south-west corner: the slope is about 42 deg at the top
    and flattens to a run-out zone of 0 to 5 deg (with the default size and relief), over a horizontal length of
    0.8 of the DEM's diagonal and a drop of ``relief`` m. A gully 15 m deep
    and 160 m wide follows the path's axis, and the ground rises by 20 % to
    either side of it. Outside a ragged oval around the path the DEM has no
    data (NaN), as clipped DEMs of real paths do; nodata therefore reaches
    the grid's edges in most places.

    Parameters
    ----------
    shape : (int, int)
        Rows and columns of nodes (default the size of a 5 m Tyrolean path DEM).
    cell_size : float
        Node spacing (m).
    path_angle : float
        Direction of the fall line (deg from the x axis, counter-clockwise).
    relief : float
        Drop from the top of the path to the run-out zone (m).

    Returns
    -------
    ndarray of float, shape ``shape``
        Elevation (m), rows from south to north; NaN where there is no data.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche.examples import mountain_path
    >>> z = mountain_path(shape=(44, 52), cell_size=50.0)
    >>> z.shape, bool(np.isnan(z).any()), bool(np.isnan(z).all())
    ((44, 52), True, False)
    >>> round(float(np.nanmax(z) - np.nanmin(z)))  # the relief, the rise above the path's top, the gully sides
    1138
    """
    n_rows, n_cols = (int(v) for v in shape)
    cell = _positive("cell_size", cell_size, "m")
    theta = math.radians(float(path_angle))
    y, x = np.mgrid[0:n_rows, 0:n_cols] * cell
    extent_x, extent_y = (n_cols - 1) * cell, (n_rows - 1) * cell
    x0, y0 = 0.1 * extent_x, 0.1 * extent_y
    s = (x - x0) * math.cos(theta) + (y - y0) * math.sin(theta)  # along the path
    n = -(x - x0) * math.sin(theta) + (y - y0) * math.cos(theta)  # across it
    length = 0.8 * math.hypot(extent_x, extent_y)
    # concave profile: z = relief (1 - s / L)^2.5 on [0, L] (slope 2.5 relief / L at the top), 0 beyond
    t = np.clip(s / length, 0.0, 1.0)
    z = relief * (1.0 - t) ** 2.5 + np.where(s < 0.0, -2.5 * relief / length * s, 0.0)
    z += 0.2 * np.abs(n) - 15.0 * np.clip(1.0 - (n / 80.0) ** 2, 0.0, None)
    # a ragged oval around the path; no data outside it
    centre = 0.5 * length
    angle = np.arctan2(n, s - centre)
    ragged = 1.0 + 0.08 * np.sin(5.0 * angle) + 0.05 * np.sin(11.0 * angle + 1.0)
    inside = ((s - centre) / (0.62 * length)) ** 2 + (n / (0.22 * length)) ** 2 <= ragged**2
    return np.where(inside, z, np.nan)
